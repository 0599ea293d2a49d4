# The default motor: the smallest documented deviation from the paper's Table 4 that
# reproduces its operating principle (90 deg per stage, two stages per period, at
# U = 1.0 V, Ts = 12.5 s with the phases of eq 7). Every deviation is listed below with
# its reason; benchmarks/bench_motor.py measures the limits quoted (friction, step rate,
# pull-out torque, tilt window) on whole-strip contact.
name: paper_stepping
description: >-
  Stepping IPMC motor after the paper's principle: two teeth, four strips at 90 deg,
  pawl-like tilted strips, small hub.
actuator:
  config: actuator.yaml
  sample: 1
mechanics:
  config: mechanics.yaml
rotor:
  inner_diameter_m: 0.001
  outer_diameter_m: 0.0036
  thickness_m: 0.007
  tooth_height_m: 0.0027
  tooth_length_m: 0.002
  n_teeth: 2
  density_kg_m3: 1200.0
  viscous_friction_nms: 1.0e-6
  coulomb_friction_nm: 0.0
  load_torque_nm: 0.0
  initial_angle_deg: -38.9
stator:
  clamp_radius_m: 0.03925
  actuator_angles_deg: [0.0, 270.0, 180.0, 90.0]
  tilt_deg: 6.0
  polarity: [1, 1, -1, -1]
contact:
  # Coulomb friction between strip and tooth (stick and slip). Assumption: the paper gives
  # none; 0.3 is a mid value for dry polymer-on-polymer sliding (platinum-plated Nafion on
  # a rubber or plastic tooth); a wet strip may be lower. 0 turns friction off.
  friction_coefficient: 0.3
physics:
  time_step_s: 0.001
drive:
  # The paper's drive, eq (7): U = 1.0 V, Ts = 12.5 s, phases phi_k in rad (0 or pi: the
  # strips 180 deg apart push together). The single source of the drive's defaults: the
  # CLI, the benchmarks and driver_node's parameters take them from here.
  amplitude_v: 1.0
  period_s: 12.5
  # Shortest period a velocity command may ask for: the open loop at 1 V loses steps
  # below Ts = 9.55 s; 11 s keeps a margin.
  min_period_s: 11.0
  phase_offsets_rad: [0.0, 3.141592653589793, 3.141592653589793, 0.0]
  # Output limit: the highest voltage the paper puts on a strip.
  max_voltage_v: 2.5
  # Fastest speed asked of the closed loop: its top speed at 1 V is 0.492 rad/s
  # (benchmarks/bench_closed_loop.py); asked for more it slips.
  max_speed_radps: 0.5
  closed_loop:                  # encoder commutation (model/drive.py ClosedLoopDrive)
    kp_v_per_rad: 1.5           # last-stage position servo
    ki_v_per_rad_s: 0.1
    kd_v_per_radps: 4.0         # on the speed error
    advance_rad: 0.0            # commutation advance
    handoff_overlap_s: 1.0      # previous pushers keep pushing after a stage switch
deviations:
  - >-
    Rotor: a 3.6 mm hub (1 mm bore) with 2.7 mm teeth, tooth tip radius 4.5 mm, instead of
    Table 4's 80/84 mm ring with 0.75 mm teeth. A strip tip at 1.0 V swings about +-5.4 mm;
    on the 42.75 mm tooth circle that is +-7 deg, so no handoff between strips 90 deg apart
    is possible; at 4.5 mm the tip's path through the tooth annulus spans more than the
    90 deg a stage needs. On whole-strip contact steady 90 deg stages are made for tooth
    heights of 2.1 to 3.9 mm (benchmarks/bench_motor.py).
  - >-
    Viscous friction 1.0e-6 N m s instead of Table 4's 0.8e-4. The work two strips can do in
    a stage (a contact force below 0.2 mN, the strip's 0.5 mN blocking force less what bends
    it round the tooth, over a few mm) cannot turn the rotor 90 deg against 0.8e-4 N m s;
    with this geometry and whole-strip contact with friction, steps are lost above about
    1.7e-6 N m s (benchmarks/bench_motor.py measures the threshold).
  - >-
    Stator layout (the paper gives none): four strips clamped at 39.25 mm radius, 90 deg
    apart in the order 2, 1, 4, 3 along the rotation, each tilted 6 deg from radial like a
    pawl; strips 3 and 4 mounted with reversed polarity so that the paper's phases (eq 7)
    make 1 and 3 push while 2 and 4 bend clear, and the reverse. Measured on whole-strip
    contact: steady 90 deg stages for clamp radii of 38.85 to 39.45 mm and tilts of 1.0 to
    6.5 deg (benchmarks/bench_motor.py).
  - >-
    Tooth 1 starts at -38.9 deg from actuator 1: the handoff position of this geometry (the
    paper's section 3.3 puts it midway between actuators 2 and 1, -45 deg; the 6 deg tilt
    moves it), so that the first stage is a full 90 deg too. The straight strips' tips (at
    4.58 mm from the axis, with half the 180 um thickness 10 um inside the 4.5 mm tooth
    tops) would touch a tooth turned under them; at this start none is, and a start inside
    a tooth is refused.
  - >-
    Strip-tooth contact with Coulomb friction, coefficient 0.3 (an assumption: the paper
    gives none; the stages hold for 0 to 0.6 and are lost at 0.7, measured). With true
    contact of the whole strip (its thickness, the tooth's flanks, top face and corners)
    these numbers still make 90 deg stages at U = 1.0 V, Ts = 12.5 s: the pushing strip's
    tip rests on the rear flank and its body on the tooth's top corner, which now carries
    part of the push instead of being passed through.
