# VSS position control of the thesis's servo system (Chapter IV, eq 121-124, Figures 77-80):
# a 1-inch step of the position reference at t = 0.
#
#   reference --r--> controller <--c-- cylinder.x
#                        |
#                        i--> valve.A ==line_a==> cylinder.A | piston | cylinder.B ==line_b==> valve.B
#
# The servo system of step_response.yaml (Table II, Appendix E's volumes, 10-inch lines, 4 sections).
#
# The thesis's law: sigma = 495630.6 x1 + 60 x2 + x3 (eq 121), u = psi1 x1 + psi2 x2 (eq 122),
# psi1 = 10 / -800 (eq 123), psi2 = 40 / -4 (eq 124), in mA and in, plus eq 88's
# delta0 sgn(sigma) with delta0 = 0.5 mA. Without it (--set controller.delta0=0, the thesis's
# eq 122) the piston creeps and stops 0.35 mm short: eq 88 has no integral action, and once
# psi1 x1 is small Coulomb friction holds the piston. With it, pure
# switching (boundary_layer 0, as the thesis) settles and then chatters, the current jumping by
# up to +-5 mA from sample to sample (delta0 and the psi switching on x2); the boundary layer
# is the cure:
#   orchestrate run scenarios/vss_position.yaml --set controller.boundary_layer='0.1 mm'
description: VSS position control, 1-inch step, 10-inch lines (thesis eq 121-124, Figure 77)
stop_time: 1 s
step: auto

components:
  reference:
    type: SignalSource
    parameters:
      kind: step
      amplitude: 1 in
  controller:
    type: VSSController
    parameters:
      sample_time: 0.1 ms
      saturation: 20 mA
      order: 3
      c1: 495630.6            # 1/s^2
      c2: 60                  # 1/s
      alpha1: 10 mA/in
      beta1: -800 mA/in
      alpha2: 40 mA*s/in
      beta2: -4 mA*s/in
      delta0: 0.5 mA
      boundary_layer: 0 in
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

record: [reference.y, cylinder.x, controller.current, controller.error, controller.x2, controller.x3, controller.sigma, cylinder.v]

# The plant for orchestrate vss-check: the 10-inch system's velocity per current as the pulse
# test identifies it (orchestrate identify scenarios/pulse_test.yaml: 109 Hz, damping 0.026), integrated once for the position; SI.
plant: {numerator: [1.4516e6], denominator: [1, 35.02, 4.6867e5, 0]}
