# Position control of a 1-inch step: PID against VSS, pure switching and with a boundary layer
# (thesis Figure 80).
#   orchestrate compare scenarios/compare_position.yaml
description: Position control, 1-inch step, 10-inch lines - PID vs VSS (thesis Figure 80)
variable: cylinder.x
current: valve.i
cases:
  PID: {scenario: pid_position.yaml}
  VSS: {scenario: vss_position.yaml}
  VSS, boundary layer 0.1 mm: {scenario: vss_position.yaml, set: {controller.boundary_layer: 0.1 mm}}
  VSS, eq 122 (no delta0): {scenario: vss_position.yaml, set: {controller.delta0: 0 mA}}
