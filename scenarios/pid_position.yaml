# PID position control of the thesis's servo system (Chapter IV "Position Control", Figure 76):
# a 1-inch step of the position reference at t = 0.
#
#   reference --r--> controller <--c-- cylinder.x
#                        |
#                        i--> valve.A ==line_a==> cylinder.A | piston | cylinder.B ==line_b==> valve.B
#
# The servo system of step_response.yaml (Table II, Appendix E's volumes, 10-inch lines, 4 sections).
#
# The gains are Powell's on this scenario (orchestrate tune scenarios/pid_position.yaml --method
# powell, started from the thesis's): Kp 25.72 A/m, Ki 9238 A/(m s), Kd -0.0028 A s/m, rounded,
# Kd set to 0 (it changes the ISE by 1e-6 of itself). The thesis's gains of Appendix O
# (Kp = 6.25, Ki = 4.46, Kd = 1.64, discrete, mA and in, 0.1 ms), i.e.
#   --set controller.Kp='6.25 mA/in' --set controller.Ki='44600 mA/in/s' --set controller.Kd='1.64e-4 mA*s/in'
# leave an 8 % oscillation after 1 s in this model: their proportional gain, 6.25 mA/in
# (0.25 A/m), which in eq 85 acts on the measurement and damps the loop, is 1/100 of Powell's.
description: PID position control, 1-inch step, 10-inch lines (thesis Figure 76)
stop_time: 1 s
step: auto

components:
  reference:
    type: SignalSource
    parameters:
      kind: step
      amplitude: 1 in
  controller:
    type: PIDController
    parameters:
      sample_time: 0.1 ms
      saturation: 20 mA
      Kp: 25.7 A/m
      Ki: 9240 A/m/s
      Kd: 0 A*s/m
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
  - [cylinder.x, controller.measurement]
  - [controller.current, valve.i]
  - [valve.A, line_a.a]
  - [line_a.b, cylinder.A]
  - [cylinder.B, line_b.a]
  - [line_b.b, valve.B]

record: [reference.y, cylinder.x, controller.current, controller.error, cylinder.v]
