# Velocity control: open loop against PID against VSS (thesis Figures 72, 74, 75).
#   orchestrate compare scenarios/compare_velocity.yaml
description: Velocity control, 10-inch lines - open loop (5 mA step) vs PID vs VSS (thesis Figure 75)
variable: cylinder.v
current: valve.i
reference: 0.8267 in/s        # the open loop's target: the 5 mA steady speed (Table III)
cases:
  open loop: {scenario: step_response.yaml}
  PID: {scenario: pid_velocity.yaml}
  VSS: {scenario: vss_velocity.yaml}
