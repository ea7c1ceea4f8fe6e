# VSS position control on the calibrated rig (Chapter V "VSS Position Control", eq 130-133,
# Figure 100): the system of rig_position.yaml (the rig calibrated to eqs 128-129, see there) under
# the thesis's variable-structure law of the 10-inch rig, sigma = 44 x1 + 7 x2 + x3,
# u = psi1 x1 + psi2 x2, psi1 = +-300, psi2 = +-15, in mA and V of the LVDT (1 V = 5.77/1.5 in),
# sampled every 26 ms, +-10 mA. The 100-inch law (eq 134-137): --set line_a.length='100 in'
# --set line_b.length='100 in' --set controller.c1=28 --set controller.c2=6
# --set controller.alpha1='100 mA/(3.8467 in)' --set controller.beta1='-160 mA/(3.8467 in)'
# --set controller.alpha2='10 mA*s/(3.8467 in)' --set controller.beta2='-20 mA*s/(3.8467 in)'.
# Table VII's rig under the same law: rig_position_vss_table_vii.yaml.
description: Rig position control, the calibrated rig, the thesis's VSS (eq 130-133), 5.77-inch step, 10-inch lines, 26 ms (thesis Figure 100)
stop_time: 30 s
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
      orifice_width: 0.8279 mm      # calibrated (rig_position.yaml)
      spool_dynamics: second_order
      spool_natural_frequency: 3.825 Hz
      spool_damping: 2.027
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
      friction_coefficient: 0.0001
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
