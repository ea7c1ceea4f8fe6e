# VSS velocity control of the thesis's servo system (Chapter IV "VSS Control", eq 117-120,
# Figures 73-75): the reference ramps to the 5 mA steady speed (0.8267 in/s) in 10 ms.
#
#   reference --r--> controller <--c-- cylinder.v
#                        |
#                        i--> valve.A ==line_a==> cylinder.A | piston | cylinder.B ==line_b==> valve.B
#
# The servo system of step_response.yaml (Table II, Appendix E's volumes, 10-inch lines, 4 sections).
#
# The thesis's law: sigma = 10 x1 + x2 (eq 117), u = psi1 x1 + psi2 x2 (eq 118, which prints
# psi1 twice), psi1 = +-30 (eq 119), psi2 = 0.005 / -0.001 (eq 120), in mA and in/s. Eq 88 has
# no integral action, so u goes to 0 with the error and cannot hold a speed; the offset feeds
# the 5 mA forward that the speed needs (without it the error stays near 40 %). Pure switching
# (boundary_layer 0) chatters at the steady speed, as the thesis saw; try the boundary layer:
#   orchestrate run scenarios/vss_velocity.yaml --set controller.boundary_layer='5 m/s'
description: VSS velocity control, ramp to 0.8267 in/s, 10-inch lines (thesis eq 117-120, Figure 73)
stop_time: 0.3 s
step: auto

components:
  reference:
    type: SignalSource
    parameters:
      kind: ramp
      amplitude: 0.8267 in/s
      rise_time: 10 ms
  controller:
    type: VSSController
    parameters:
      sample_time: 0.1 ms
      saturation: 20 mA
      offset: 5 mA            # feed-forward of the steady current
      order: 2
      c1: 10                  # 1/s
      alpha1: 30 mA/(in/s)
      beta1: -30 mA/(in/s)
      alpha2: 0.005 mA*s/(in/s)
      beta2: -0.001 mA*s/(in/s)
      boundary_layer: 0 in/s  # pure switching, as the thesis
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

record: [reference.y, cylinder.v, controller.current, controller.error, controller.x2]

# The plant for orchestrate vss-check: the 10-inch system's velocity per current as the pulse
# test identifies it (orchestrate identify scenarios/pulse_test.yaml: 109 Hz, damping 0.026); SI.
plant: {numerator: [1.4516e6], denominator: [1, 35.02, 4.6867e5]}
