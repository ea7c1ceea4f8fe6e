# PID velocity control of the thesis's servo system (Chapter IV "Velocity Control", Figures 71-72):
# the reference ramps to the 5 mA steady speed (0.8267 in/s, Table III) in 10 ms and holds.
#
#   reference --r--> controller <--c-- cylinder.v
#                        |
#                        i--> valve.A ==line_a==> cylinder.A | piston | cylinder.B ==line_b==> valve.B
#
# The servo system of step_response.yaml (Table II, Appendix E's volumes, 10-inch lines, 4 sections).
#
# The gains are Powell's of Appendix L (Kp = 12.98, Ki = 0.44, Kd = 39.60, discrete, in mA and
# in/s, at the 0.1 ms sample time) as continuous gains: Ki = 0.44 / 0.1 ms, Kd = 39.60 * 0.1 ms
# (eq 84). Tune them here with
#   orchestrate tune scenarios/pid_velocity.yaml --method powell
description: PID velocity control, ramp to 0.8267 in/s, 10-inch lines (thesis Figures 71-72)
stop_time: 0.3 s
step: auto                    # the Courant step of the lines, 57.0 us

components:
  reference:
    type: SignalSource
    parameters:
      kind: ramp
      amplitude: 0.8267 in/s
      rise_time: 10 ms
  controller:
    type: PIDController
    parameters:
      sample_time: 0.1 ms
      saturation: 20 mA       # the rated current (Appendix M clamps at +-20 mA)
      Kp: 12.98 mA/(in/s)
      Ki: 4400 mA/(in/s)/s    # 0.44 per 0.1 ms sample
      Kd: 3.96e-3 mA*s/(in/s) # 39.60 times 0.1 ms
  valve:
    type: Servovalve
    parameters:
      supply_pressure: 500 psi
      port_volume_A: 0.5 in^3
      port_volume_B: 0.5 in^3
  line_a:                     # valve port A to cylinder chamber A
    type: Line
    parameters:
      length: 10 in
      diameter: 0.25 in
      sections: 4
  line_b:                     # cylinder chamber B to valve port B
    type: Line
    parameters:
      length: 10 in
      diameter: 0.25 in
      sections: 4
  cylinder:
    type: Cylinder
    parameters:
      mass: 100 lb
      friction_coefficient: 0.1
      chamber_volume_A: 2 in^3
      chamber_volume_B: 2 in^3

connections:
  - [reference.y, controller.reference]
  - [cylinder.v, controller.measurement]
  - [controller.current, valve.i]
  - [valve.A, line_a.a]
  - [line_a.b, cylinder.A]
  - [cylinder.B, line_b.a]
  - [line_b.b, valve.B]

record: [reference.y, cylinder.v, controller.current, controller.error, cylinder.x, cylinder.A.p, cylinder.B.p]
