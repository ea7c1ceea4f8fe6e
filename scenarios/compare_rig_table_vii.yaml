# The rig (Chapter V): PI against PID against VSS with the rig's 26 ms controller period
# (thesis Figures 96-101). PI and PID gains are Powell's (rig_position_table_vii.yaml says where the
# thesis's are): the PID's from orchestrate tune scenarios/rig_position_table_vii.yaml --method powell
# --start '1.77 A/m,176 A/m/s,0.002 A*s/m' (ISE 0.00662557 m^2 s, the PI's 0.00662560).
# Two VSS: the thesis's law (eq 130-133), which on this model falls into a +-10 mA period-2
# oscillation 26 mm short of the reference; and a law for the 26 ms period designed here,
# sigma = 5 x1 + x2, psi1 = 1.5 / 0.5 A/m, delta0 = 1 mA, which reaches the reference and
# chatters there by +-1.4 mA, sigma changing sign at every sample, as the thesis saw on the rig.
#   orchestrate compare scenarios/compare_rig_table_vii.yaml
description: Rig position control, 5.77-inch step, 26 ms period - PI vs PID vs VSS (thesis Figures 96-101)
variable: cylinder.x
current: valve.i
cases:
  PI: {scenario: rig_position_table_vii.yaml}
  PID: {scenario: rig_position_table_vii.yaml, set: {controller.Kp: 2.15 A/m, controller.Ki: 160 A/m/s, controller.Kd: 0.00076 A*s/m}}
  VSS, eq 130-133: {scenario: rig_position_vss_table_vii.yaml}
  VSS, order 2 with delta0:
    scenario: rig_position_vss_table_vii.yaml
    set: {controller.order: 2, controller.c1: 5, controller.c2: 0, controller.alpha1: 1.5 A/m, controller.beta1: 0.5 A/m,
          controller.alpha2: 0, controller.beta2: 0, controller.delta0: 1 mA}
