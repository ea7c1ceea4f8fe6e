# The thesis's rig (Chapter V, Table VII) in open loop: the piston's velocity after a 2.5 mA step
# of the valve current at 35 ms (Figures 90-95), 10-inch 5/32 lines (100-inch lines:
# --set line_a.length='100 in' --set line_b.length='100 in' --set signal.start_time='70 ms').
# The system of rig_position.yaml without its controller (see there for Table VII and what is
# chosen here), the piston at mid-stroke. Calibrated to the thesis's identified responses (eqs
# 128, 129) by orchestrate calibrate scenarios/rig_calibration.yaml, which writes each case's
# calibrated scenario; rig_position.yaml carries the fit.
description: Rig open loop, 2.5 mA valve-current step at 35 ms, 10-inch 5/32 lines (thesis Figures 90-93), Table VII
stop_time: 0.6 s
step: auto

components:
  signal:
    type: SignalSource
    parameters:
      kind: step
      amplitude: 2.5 mA
      start_time: 35 ms
  valve:
    type: Servovalve
    parameters:
      supply_pressure: 500 psi
      orifice_width: 0.593 in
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
      friction_coefficient: 0.1
      stroke: 6.9 in
      chamber_volume_A: 6 in^3
      chamber_volume_B: 6 in^3
      bulk_modulus: 1.8e5 psi
      initial_pressure_A: 250 psi
      initial_pressure_B: 250 psi

connections:
  - [signal.y, valve.i]
  - [valve.A, line_a.a]
  - [line_a.b, cylinder.A]
  - [cylinder.B, line_b.a]
  - [line_b.b, valve.B]

record: [valve.i, cylinder.v, cylinder.x, cylinder.A.p, cylinder.B.p]
