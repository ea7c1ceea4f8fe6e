# The thesis's rig (Chapter V) calibrated: one parameter set for the 10- and the 100-inch lines.
#   orchestrate calibrate scenarios/rig_calibration.yaml
# The records are the thesis's own fits to what it measured (Figures 94-95), not the measurements,
# which the thesis gives only as figures: the piston velocity after a 2.5 mA step of the valve
# current, eq 128 for the 10-inch lines, V_p/I = 27/(s^2 + 90 s + 625), the step at 0.035 s, and
# eq 129 for the 100-inch lines, 13.28/(s^2 + 68 s + 400), the step at 0.07 s; sampled every
# 1 ms from 0 to 0.6 s (records/rig_velocity_10in.csv, _100in.csv; tests/test_calibrate.py
# checks them against the two transfer functions). V_p is read in in/s and I in mA: Chapter V
# calls Figures 90-93 the piston rod's velocity responses and compares them with its simulations,
# which are in inches and seconds; volts of the differentiator would need a gain it does not give.
#
# Fitted, one value for both line lengths: the valve's flow gain (its orifice width), its spool as
# a second-order lag (the reaction time the thesis could not model), and the piston's Coulomb
# friction; the rest is Table VII's (rig_velocity.yaml). The fit (2 s in-process, 6 s through the
# FMUs): NRMSE 12.7 % (10 in) and 10.1 % (100 in), above the 5 % goal, so the report calls it
# poor: the shapes agree (a spool of 3.8 Hz and damping 2.0 against Table VIII's 4.0 / 3.2 Hz and
# 1.8 / 1.7; no Coulomb friction, at its bound), but the 100-inch record settles 25 % lower than
# the 10-inch one (0.0332 against 0.0432 in/s per mA), and in the model nothing but the lines'
# resistance makes the steady flow depend on their length, which at these flows (0.17 in^3/s,
# Re 30) takes under 2 % of the supply. rig_calibration_line_resistance.yaml fits the lines' viscosity
# too and reaches the goal, at 45 times Table VII's.
description: The rig's velocity after a 2.5 mA step, 10- and 100-inch lines (thesis eqs 128-129), one parameter set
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
