# Position control on the thesis's rig (Chapter V, Figures 96-99), the rig calibrated to its own
# velocity responses (rig_calibration.yaml: eqs 128-129 with one parameter set): a 5.77-inch step
# (1.5 V of the LVDT) from near full retraction, the thesis's PI at the rig's 26 ms period, the
# current clamped to +-10 mA.
#
#   reference --r--> controller <--c-- cylinder.x
#                        |
#                        i--> valve.A ==line_a==> cylinder.A | piston | cylinder.B ==line_b==> valve.B
#
# Table VII's rig (rig_position_table_vii.yaml, where the rest is described) with what the
# calibration fitted: the valve's orifice width 0.8279 mm (a flow gain 0.054 times Table VII's),
# its spool a second-order lag of 3.825 Hz and damping 2.027, and no Coulomb friction (0.0001, the
# bound the smooth records pushed it to). 10-inch lines; 100-inch: --set line_a.length='100 in'
# --set line_b.length='100 in'.
#
# The thesis's gains, Ziegler-Nichols' (Chapter V): in mA per V of the LVDT (1 V = 5.77/1.5 in)
# and per 26 ms sample (eq 85), continuous and per metre here:
#   PI:  Kp = 0.2259 mA/V = 0.0023120 A/m, Ki = 10.7263 mA/V per sample = 4.2224 A/m/s
#   PID: --set controller.Kp=0.0030827 --set controller.Ki=8.4447 --set controller.Kd=2.6610e-7
#        (Kp 0.3012, Ki 21.4526, Kd 0.0010 mA/V)
# At 10 mA the calibrated piston moves 9.6 mm/s: the 5.77 inches take 15 s, and both end in
# +-10 mA limit cycles about the target (orchestrate compare scenarios/compare_rig.yaml).
#
# Thesis program errors not copied (Appendix Q): current := -(Ms + dMs); Ms := current flips the
# sign of the stored output every sample, and "Cn-2" stands for Cn_2 in the derivative term;
# the PID there clamps at +7.5/-12.5 mA around its 2.6 mA null offset (this valve has no null bias,
# so the offset here is 0).
description: Rig position control, the calibrated rig, the thesis's PI, 5.77-inch step, 10-inch lines, 26 ms (thesis Figures 96-99)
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
    type: PIDController
    parameters:
      sample_time: 26 ms
      saturation: 10 mA
      Kp: 0.0023120 A/m       # the thesis's PI, 0.2259 mA/V
      Ki: 4.2224 A/m/s        # 10.7263 mA/V per 26 ms sample
      Kd: 0 A*s/m
  valve:
    type: Servovalve
    parameters:
      supply_pressure: 500 psi
      orifice_width: 0.8279 mm      # calibrated (Table VII: 0.593 in)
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
      friction_coefficient: 0.0001  # calibrated (Table II: 0.1)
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

record: [reference.y, cylinder.x, controller.current, controller.error, cylinder.v, cylinder.A.p, cylinder.B.p]
