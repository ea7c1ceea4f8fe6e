# The thesis's rig (Chapter V) calibrated: one parameter set for the 10- and the 100-inch lines.
#   orchestrate calibrate scenarios/rig_calibration_line_resistance.yaml
# The records are the thesis's own fits to what it measured (Figures 94-95), not the measurements,
# which the thesis gives only as figures: the piston velocity after a 2.5 mA step of the valve
# current, eq 128 for the 10-inch lines, V_p/I = 27/(s^2 + 90 s + 625), the step at 0.035 s, and
# eq 129 for the 100-inch lines, 13.28/(s^2 + 68 s + 400), the step at 0.07 s; sampled every
# 1 ms from 0 to 0.6 s (records/rig_velocity_10in.csv, _100in.csv; tests/test_calibrate.py
# checks them against the two transfer functions). V_p is read in in/s and I in mA: Chapter V
# calls Figures 90-93 the piston rod's velocity responses and compares them with its simulations,
# which are in inches and seconds; volts of the differentiator would need a gain it does not give.
#
# As rig_calibration.yaml (see there), with the lines' viscosity fitted too (one value for both
# lines, 'also'): the only parameter of the model that makes the steady velocity depend on the
# lines' length. NRMSE 2.3 % (10 in) and 2.9 % (100 in), within the 5 % goal, but at 1.09 Pa s,
# 45 times Table VII's 3.47e-6 lb s/in^2: an effective resistance of the 100-inch lines that laminar
# flow in 5/32-inch tubes does not give (fittings, a restriction, colder oil: the thesis says
# nothing of them). At the 10 mA of the position tests that resistance takes most of the supply:
# the calibrated 100-inch rig then moves at 3.4 mm/s (the 5.77 inches in 43 s), the 10-inch one at
# 10 mm/s, where the thesis's rig took the two alike.
description: The rig's velocity after a 2.5 mA step, 10- and 100-inch lines (thesis eqs 128-129), one parameter set with the lines' viscosity
cases:
  10 in:
    scenario: rig_velocity.yaml
    set: {signal.start_time: 35 ms, valve.spool_dynamics: second_order}
    record: records/rig_velocity_10in.csv
    step_at: 35 ms
    compare:
      cylinder.v: {column: velocity}
  100 in:
    scenario: rig_velocity.yaml
    set: {line_a.length: 100 in, line_b.length: 100 in, signal.start_time: 70 ms, valve.spool_dynamics: second_order}
    record: records/rig_velocity_100in.csv
    step_at: 70 ms
    compare:
      cylinder.v: {column: velocity}
parameters:
  valve.orifice_width: {start: 0.1 in, bounds: [0.001 in, 1 in], scale: log}
  valve.spool_natural_frequency: {start: 10 Hz, bounds: [0.5 Hz, 200 Hz], scale: log}
  valve.spool_damping: {start: 1, bounds: [0.1, 20], scale: log}
  cylinder.friction_coefficient: {start: 0.05, bounds: [0.0001, 0.3], scale: log}
  line_a.viscosity: {start: 3.47e-6 lbf*s/in^2, bounds: [1e-6 lbf*s/in^2, 1e-3 lbf*s/in^2], scale: log, also: [line_b.viscosity]}
