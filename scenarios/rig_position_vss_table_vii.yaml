# VSS position control on the thesis's rig (Chapter V "VSS Position Control", eq 130-133,
# Figures 100-101): the system of rig_position_table_vii.yaml (see there) under the variable-structure law
# of the 10-inch rig, sigma = 44 x1 + 7 x2 + x3, u = psi1 x1 + psi2 x2, psi1 = +-300,
# psi2 = +-15, in mA and V of the LVDT (1 V = 5.77/1.5 in), sampled every 26 ms, +-10 mA.
# The 100-inch law (eq 134-137, Appendix R): c1 28, c2 6, alpha1 100, beta1 -160, alpha2 10,
# beta2 -20. Appendix R clamps with "if current > 15 then current := 10", which lets 10-15 mA
# through; the clamp here is +-10 mA.
#
# The thesis saw chattering at the reference and the sliding surface "pierced", and blamed the
# 26 ms period among others. On this model (Table VII's valve, 15 times the gain of the thesis's
# identified eq 128) the law falls into a +-10 mA oscillation of period two samples, sigma
# changing sign at every sample, 26 mm short of the reference: the 26 ms differences x2, x3 of a
# plant this fast are no derivatives. The thesis chose c1 = a2 + c2 (c2 - a3) from eq 128
# (625 + 7 (7 - 90) = 44; eq 129: 400 + 6 (6 - 68) = 28), i.e. gamma2 = 0 of eq 90. A law for
# the 26 ms period that reaches the reference and chatters there (compare_rig_table_vii.yaml):
#   --set controller.order=2 --set controller.c1=5 --set controller.alpha1='1.5 A/m'
#   --set controller.beta1='0.5 A/m' --set controller.alpha2=0 --set controller.beta2=0
#   --set controller.c2=0 --set controller.delta0='1 mA'
description: Rig position control, VSS, 5.77-inch step, 10-inch 5/32 lines, 26 ms period (thesis Figure 100)
stop_time: 3 s
step: auto

components:
  reference:
    type: SignalSource
    parameters:
      kind: step
      offset: -3.4 in           # the piston's start, 0.05 in from full retraction
      amplitude: 5.77 in
  controller:
    type: VSSController
    parameters:
      sample_time: 26 ms
      saturation: 10 mA
      order: 3
      c1: 44                  # 1/s^2
      c2: 7                   # 1/s
      alpha1: 300 mA/(3.8467 in)
      beta1: -300 mA/(3.8467 in)
      alpha2: 15 mA*s/(3.8467 in)
      beta2: -15 mA*s/(3.8467 in)
      boundary_layer: 0 in    # pure switching, as the rig
  valve:
    type: Servovalve
    parameters:
      supply_pressure: 500 psi
      orifice_width: 0.593 in
      density: 0.793e-4 lbf*s^2/in^4
      bulk_modulus: 1.8e5 psi
      port_volume_A: 0.5 in^3
      port_volume_B: 0.5 in^3
      initial_pressure_A: 250 psi
      initial_pressure_B: 250 psi
  line_a:
    type: Line
    parameters: &rig_line
      length: 10 in
      diameter: 5/32 in
      sections: 4
      bulk_modulus: 1.8e5 psi
      density: 0.793e-4 lbf*s^2/in^4
      viscosity: 3.47e-6 lbf*s/in^2
      initial_pressure: 250 psi
  line_b:
    type: Line
    parameters: *rig_line
  cylinder:
    type: Cylinder
    parameters:
      bore: 1.976 in
      rod_diameter: 1.378 in
      mass: 400 lb
      friction_coefficient: 0.1
      stroke: 6.9 in
      chamber_volume_A: 6 in^3
      chamber_volume_B: 6 in^3
      bulk_modulus: 1.8e5 psi
      initial_position: -3.4 in
      initial_pressure_A: 250 psi
      initial_pressure_B: 250 psi

connections:
  - [reference.y, controller.reference]
  - [cylinder.x, controller.measurement]
  - [controller.current, valve.i]
  - [valve.A, line_a.a]
  - [line_a.b, cylinder.A]
  - [cylinder.B, line_b.a]
  - [line_b.b, valve.B]

record: [reference.y, cylinder.x, controller.current, controller.error, cylinder.v, controller.x2]
