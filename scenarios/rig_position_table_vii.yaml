# Position control on the thesis's rig (Chapter V, Table VII, Figures 96-99): a 5.77-inch step
# (1.5 V of the LVDT) from near full retraction, the controller sampling every 26 ms (the rig's
# period, Appendices Q-R) with the current clamped to +-10 mA.
#
#   reference --r--> controller <--c-- cylinder.x
#                        |
#                        i--> valve.A ==line_a==> cylinder.A | piston | cylinder.B ==line_b==> valve.B
#
# Table VII: oil of 1.8e5 psi, 0.793e-4 lb s^2/in^4, 3.47e-6 lb s/in^2; 500 psi supply; 400 lbf of
# piston and load; 5/32-inch lines of 10 in (100 in: --set line_a.length='100 in' --set
# line_b.length='100 in'); bore 1.976 in, rod 1.378 in, stroke 6.9 in; valve flow gain
# Kqi = 0.0689 in^3/s per sqrt(psi) and mA, i.e. Cd w Ki sqrt(2/rho) with Table II's Cd and Ki
# and an orifice width of 0.593 in. Not in the thesis, chosen here: chambers of 6 in^3 at
# mid-stroke (0.57 in^3 left at full retraction), valve port volumes of 0.5 in^3, every
# pressure at Ps/2 at the start, Table II's friction coefficient 0.1.
#
# The gains are Powell's on this scenario (orchestrate tune scenarios/rig_position_table_vii.yaml --method
# powell --params Kp,Ki, started from the thesis's PI; ISE 0.0066256 m^2 s against the thesis's
# 0.0070413 and Ziegler-Nichols' PI 0.0066352). The thesis's PI (Chapter V, Ziegler-Nichols:
# Kp = 0.2259, Ki = 10.7263, in mA per V of the LVDT, discrete at 26 ms) is, per inch
# (1 V = 5.77/1.5 in) and continuous (Ki / 26 ms),
#   --set controller.Kp='0.2259 mA/(3.8467 in)' --set controller.Ki='10.7263 mA/(3.8467 in)/(26 ms)'
# and its PID adds Kp 0.3012, Ki 21.4526, Kd 0.0010 (--set controller.Kd='0.001 mA*26 ms/(3.8467 in)');
# on this model they end in +-10 mA limit cycles of 1.3 and 2.0 Hz (their proportional gains
# are too small to damp the integrating plant). The VSS of Figures 100-101 is
# rig_position_vss_table_vii.yaml; PI, PID and VSS together: orchestrate compare scenarios/compare_rig_table_vii.yaml
#
# Thesis program errors not copied (Appendix Q): current := -(Ms + dMs); Ms := current flips the
# sign of the stored output every sample, and "Cn-2" stands for Cn_2 in the derivative term;
# the PID there clamps at +7.5/-12.5 mA around its 2.6 mA null offset (this valve has no null bias,
# so the offset here is 0).
description: Rig position control, PI, 5.77-inch step, 10-inch 5/32 lines, 26 ms period (thesis Figures 96-99)
stop_time: 3 s
step: auto

components:
  reference:
    type: SignalSource
    parameters:
      kind: step
      offset: -3.4 in           # the piston's start, 0.05 in from full retraction
      amplitude: 5.77 in
  controller:
    type: PIDController
    parameters:
      sample_time: 26 ms
      saturation: 10 mA
      Kp: 1.92 A/m
      Ki: 197.5 A/m/s
      Kd: 0 A*s/m             # a PI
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
      initial_position: -3.4 in
      initial_pressure_A: 250 psi
      initial_pressure_B: 250 psi

connections:
  - [reference.y, controller.reference]
  - [cylinder.x, controller.measurement]
  - [controller.current, valve.i]
  - [valve.A, line_a.a]
  - [line_a.b, cylinder.A]
  - [cylinder.B, line_b.a]
  - [line_b.b, valve.B]

record: [reference.y, cylinder.x, controller.current, controller.error, cylinder.v, cylinder.A.p, cylinder.B.p]
