# The calibrated rig (rig_position.yaml, rig_calibration.yaml) under the thesis's own controllers,
# the six runs of Chapter V: PI and PID (Ziegler-Nichols' gains, per LVDT volt and 26 ms sample,
# Figures 96-99) and the VSS of eqs 130-137 (Figures 100-101), each with 10- and 100-inch lines,
# +-10 mA, the 5.77-inch step. Table VII's rig with gains tuned for it: compare_rig_table_vii.yaml.
#   orchestrate compare scenarios/compare_rig.yaml
description: The calibrated rig under the thesis's PI, PID and VSS, 10- and 100-inch lines, 26 ms (thesis Figures 96-101)
variable: cylinder.x
current: valve.i
cases:
  PI 10 in: {scenario: rig_position.yaml}
  PID 10 in:
    scenario: rig_position.yaml
    set: {controller.Kp: 0.0030827 A/m, controller.Ki: 8.4447 A/m/s, controller.Kd: 2.6610e-7 A*s/m}
  VSS 10 in: {scenario: rig_position_vss.yaml}
  PI 100 in: {scenario: rig_position.yaml, set: {line_a.length: 100 in, line_b.length: 100 in}}
  PID 100 in:
    scenario: rig_position.yaml
    set: {line_a.length: 100 in, line_b.length: 100 in, controller.Kp: 0.0030827 A/m, controller.Ki: 8.4447 A/m/s,
          controller.Kd: 2.6610e-7 A*s/m}
  VSS 100 in:
    scenario: rig_position_vss.yaml
    set: {line_a.length: 100 in, line_b.length: 100 in, controller.c1: 28, controller.c2: 6,
          controller.alpha1: 100 mA/(3.8467 in), controller.beta1: -160 mA/(3.8467 in),
          controller.alpha2: 10 mA*s/(3.8467 in), controller.beta2: -20 mA*s/(3.8467 in)}
