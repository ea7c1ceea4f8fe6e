# Pulse test of the thesis's servo system (Appendix H, "waterhammer effect"; Figures 59-66):
# the trapezoid current pulse of 10 mA (2 ms up, 2 ms hold, 2 ms down) into the valve, with
# 10-inch lines, 1 s. Its input and output are what pulse-test identification works on.
#
#   signal --i--> valve.A ==line_a==> cylinder.A | piston | cylinder.B ==line_b==> valve.B
#
# Configuration of the thesis's Appendix E: Table II values (the component defaults), valve
# port volumes of 0.5 in^3, chambers of Va/2 - 0.5 = 2 in^3 with the piston at mid-stroke,
# 4 sections per line, every pressure zero and the piston at rest at the start.
description: Pulse test, 10 mA trapezoid pulse, 10-inch lines (thesis Appendix H)
stop_time: 1 s
step: auto                    # the Courant step of the lines: 10 in / (4 * c0) = 57.0 us

components:
  signal:
    type: SignalSource
    parameters:
      kind: trapezoid
      amplitude: 10 mA
      start_time: 0 s
      rise_time: 2 ms
      hold_time: 2 ms
      fall_time: 2 ms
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
  - [signal.y, valve.i]
  - [valve.A, line_a.a]
  - [line_a.b, cylinder.A]
  - [cylinder.B, line_b.a]
  - [line_b.b, valve.B]

# current, piston velocity and position, and the four port pressures
record: [valve.i, cylinder.v, cylinder.x, valve.A.p, cylinder.A.p, cylinder.B.p, valve.B.p]
