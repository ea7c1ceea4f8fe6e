# Tables III-V and Figures 16-17 of the thesis: natural frequency and damping of the servo
# system against line length (10, 100, 200 in) and valve current (5 to 20 mA), from the linear
# theory (lumped-mass lines, eq 91-93) and from pulse-test identification of the co-simulation
# (the Appendix H pulse, its amplitude the current), side by side.
#
#   orchestrate sweep scenarios/sweep_lines.yaml --workers 2
description: Natural frequency and damping against line length and current (Tables III-V, Figures 16-17)
scenario: pulse_test.yaml
input: valve.i
output: cylinder.v
grid:
  - line_a.length,line_b.length: [10 in, 100 in, 200 in]
  - signal.amplitude: [5 mA, 10 mA, 15 mA, 20 mA]
