# The paper's Table 4 exactly as printed: 80/84 mm rubber ring, 0.75 mm x 2 mm teeth, 7 mm
# thick, viscous friction 0.8e-4 N m s. The stator layout (not given by the paper) is the one
# of paper_stepping scaled to reach the teeth: strip tips 0.4 mm inside the tooth height.
# Whatever the physics gives is the tested behaviour: a few degrees, then a stall.
name: paper_literal
description: >-
  Table 4 literally: the tips reach only a few degrees of the 84 mm ring, then the
  rotor stalls.
actuator:
  config: actuator.yaml
  sample: 1
mechanics:
  config: mechanics.yaml
rotor:
  inner_diameter_m: 0.080
  outer_diameter_m: 0.084
  thickness_m: 0.007
  tooth_height_m: 0.00075
  tooth_length_m: 0.002
  n_teeth: 2
  density_kg_m3: 1200.0
  viscous_friction_nms: 8.0e-5
  coulomb_friction_nm: 0.0
  load_torque_nm: 0.0
  initial_angle_deg: -3.5
stator:
  clamp_radius_m: 0.07897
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
  # The paper's drive, eq (7), as printed: U = 1.0 V, Ts = 12.5 s, phases in rad. The
  # limits and the closed-loop gains are paper_stepping's (this rotor makes no full
  # stages, so nothing here was tuned on it).
  amplitude_v: 1.0
  period_s: 12.5
  min_period_s: 11.0
  phase_offsets_rad: [0.0, 3.141592653589793, 3.141592653589793, 0.0]
  max_voltage_v: 2.5
  max_speed_radps: 0.5
  closed_loop:
    kp_v_per_rad: 1.5
    ki_v_per_rad_s: 0.1
    kd_v_per_radps: 4.0
    advance_rad: 0.0
    handoff_overlap_s: 1.0
deviations: []
