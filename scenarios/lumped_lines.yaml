# Appendix D's "lumped mass line" system: step_response.yaml with each line replaced by a
# volume holding the line's oil (no inertia, no friction, no delay of the line's own), a 5 mA
# step at t = 0, 0.3 s. The lines of 100 and 200 in hold 4.90874 and 9.81748 in^3:
#   orchestrate run scenarios/lumped_lines.yaml --set line_a.volume='4.90874 in^3' --set line_b.volume='4.90874 in^3'
# and the comparison with the MOC lines (Figures 28-31, 34-36):
#   orchestrate compare scenarios/compare_lumped_lines.yaml
#
#   signal --i--> valve.A ==volume line_a==> cylinder.A | piston | cylinder.B ==volume line_b==> valve.B
description: Open loop, 5 mA step, lines as lumped volumes (thesis Appendix D, Figures 28-31)
stop_time: 0.3 s
step: 57.0088 us              # the 10-inch MOC system's step (nothing here chooses one)

components:
  signal:
    type: SignalSource
    parameters:
      kind: step
      amplitude: 5 mA
      start_time: 0 s
  valve:
    type: Servovalve
    parameters:
      supply_pressure: 500 psi
      port_volume_A: 0.5 in^3
      port_volume_B: 0.5 in^3
  line_a:                     # the oil of a 10-inch, 1/4-inch line: pi/4 (0.25 in)^2 10 in
    type: Volume
    parameters:
      volume: 0.490874 in^3
  line_b:
    type: Volume
    parameters:
      volume: 0.490874 in^3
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

record: [valve.i, cylinder.v, cylinder.x, valve.A.p, cylinder.A.p, cylinder.B.p, valve.B.p]
