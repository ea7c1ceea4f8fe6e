# The section-count study (thesis Figures 37-40): response delay and first-peak time of the
# servo system's 5 mA step response against the sections per line, for 10, 100 and 200-inch
# lines. With thesis_grid_step 0 s the wave speed is c0 whatever the sections (the step follows
# from them), so the figures converge as the sections grow. The thesis's "abnormally long
# delay" above four sections came from its grid-derived wave speed (Co := dx/(dt/2), one
# section per 0.1 ms step; DESIGN section 6): the 100 us points switch that on, for comparison.
#
#   orchestrate sweep scenarios/sweep_sections.yaml --workers 2
description: Response delay and first peak against sections per line (thesis Figures 37-40)
scenario: step_response.yaml
input: valve.i
output: cylinder.v
grid:
  - line_a.thesis_grid_step,line_b.thesis_grid_step: [0 s, 100 us]
  - line_a.length,line_b.length: [10 in, 100 in, 200 in]
  - line_a.sections,line_b.sections: [2, 4, 8, 16, 32]
