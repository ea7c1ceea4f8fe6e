# Lumped-volume lines (Appendix D) against MOC lines at 10, 100 and 200 in, open loop, 5 mA
# step: response delay, first peak and oscillation frequency (thesis Figures 28-31, 34-36).
#   orchestrate compare scenarios/compare_lumped_lines.yaml
description: Lines as lumped volumes vs MOC lines, 5 mA step (thesis Appendix D, Figures 28-31, 34-36)
variable: cylinder.v
current: valve.i
reference: 0.8267 in/s        # the 5 mA steady speed (Table III)
cases:
  MOC 10 in: {scenario: step_response.yaml}
  lumped 10 in: {scenario: lumped_lines.yaml}
  MOC 100 in: {scenario: step_response.yaml, set: {line_a.length: 100 in, line_b.length: 100 in}}
  lumped 100 in: {scenario: lumped_lines.yaml, set: {line_a.volume: 4.90874 in^3, line_b.volume: 4.90874 in^3}}
  MOC 200 in: {scenario: step_response.yaml, set: {line_a.length: 200 in, line_b.length: 200 in}}
  lumped 200 in: {scenario: lumped_lines.yaml, set: {line_a.volume: 9.81748 in^3, line_b.volume: 9.81748 in^3}}
