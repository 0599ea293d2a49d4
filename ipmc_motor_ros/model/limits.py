"""The model's limits, in one place (no imports: the nodes read them for their ranges).

Each is where the model stops being valid or accurate; the config loaders, the
simulators' argument checks and the ROS parameter ranges derive from these.
"""

#: Physics time step (s). The contact candidates are found at the start of a step within
#: 0.2 mm of touching: at 10 ms a strip tip at its fastest (about 5 mm/s) moves 50 um in a
#: step, well inside that margin, and the Heun step's error (2e-7 of the peak at 1 ms,
#: growing as h^2) stays below 1e-4. Below 10 us nothing is gained.
TIME_STEP_RANGE_S = (1.0e-5, 1.0e-2)
#: Physics step rate (Hz): the time step range inverted (rounded: 1 / 1e-5 is not 100000.0
#: in floating point, and a rate of 100000 Hz must be accepted).
PHYSICS_RATE_RANGE_HZ = (round(1.0 / TIME_STEP_RANGE_S[1], 6),
                         round(1.0 / TIME_STEP_RANGE_S[0], 6))
#: Teeth on a motor's rotor (at least one to push).
N_TEETH_RANGE = (1, 64)

# The drive (model/drive.py, the motor YAML's ``drive:`` and the nodes' parameters).
#: Phase voltage limit (V): the largest voltage a drive may put on a strip. The paper's
#: highest is 2.5 V; past ~10 V the circuit model (no electrolysis) means nothing.
VOLTAGE_LIMIT_RANGE_V = (0.0, 10.0)
#: Drive amplitude U of eq (7) (V).
AMPLITUDE_RANGE_V = VOLTAGE_LIMIT_RANGE_V
#: Drive period Ts of eq (7) (s): two stages per period. Below 50 ms the strips' RC time
#: (~0.1 s) leaves no bending at all; an hour is a generous slow end.
DRIVE_PERIOD_RANGE_S = (0.05, 3600.0)
#: Phase offsets phi_k of eq (7) (rad).
PHASE_OFFSET_RANGE_RAD = (-6.283185307179586, 6.283185307179586)
#: Speed limit of a velocity command (rad/s).
SPEED_LIMIT_RANGE_RADPS = (0.0, 100.0)
#: Closed-loop servo gains (kp V/rad, ki V/(rad s), kd V s/rad).
SERVO_GAIN_RANGE = (0.0, 1.0e4)
#: Commutation advance angle (rad): at most about a stage (pi / n_teeth with 1-3 teeth).
COMMUTATION_ADVANCE_RANGE_RAD = (-1.0, 1.0)
#: How long the previous pushers keep pushing after a stage switch (s).
HANDOFF_OVERLAP_RANGE_S = (0.0, 60.0)

#: The highest voltage at which the paper identified its strips (Table 3's 2.5 V). The
#: bending a strip's electrodes have seen there, its steady curvature at this voltage times
#: the half-thickness, is the surface strain up to which the model rests on measurement:
#: beyond it (a contact bending the strip further) the platinum electrodes are strained
#: past the identified range, and their surface resistance changes with the strain
#: (Punning, Kruusmaa and Aabloo, Sensors and Actuators A 133 (2007) 200-209), which the
#: circuit model does not include.
SURFACE_STRAIN_IDENTIFIED_AT_V = 2.5

#: The turn of a strip's tangent, clamp to tip (rad), from which it can touch itself (a
#: curl; below it any two points ``l`` apart along the strip are ``l cos(turn / 2)`` apart
#: or more). No self-contact is solved: the model reports the largest turn and warns here.
SELF_CONTACT_TURN_RAD = 3.141592653589793

#: External load torque on the rotor (N m): far beyond what the strips carry (~1e-6 N m).
LOAD_TORQUE_RANGE_NM = (-1.0, 1.0)
#: Closed loop: how long the rotor may gain less than a quarter stage toward its target
#: before the drive calls it stalled and holds where it is (s; 0 = never).
STALL_TIMEOUT_RANGE_S = (0.0, 3600.0)
#: Amplitude ramp-in at the start of the drive (s).
RAMP_RANGE_S = (0.0, 600.0)

# The simulated encoder (model/drive.py Encoder and sim_node's encoder_* parameters).
#: Counts per revolution.
ENCODER_COUNTS_RANGE = (4, 1 << 24)
#: Count noise, standard deviation (counts).
ENCODER_NOISE_RANGE_COUNTS = (0.0, 1000.0)
#: Time constant of the velocity estimate (s; 0 = raw differences).
ENCODER_FILTER_RANGE_S = (0.0, 100.0)

#: Poisson's ratio of the strip (a linear elastic solid: above -1, below 0.5).
POISSON_RATIO_RANGE = (-0.99, 0.49)

# Injected faults (model/faults.py, sim_node's fault.* parameters, ipmc-motor motor --fault).
#: Factor on a strip's electrode resistance Ra (cracked electrodes raise it; below 1 a
#: repaired or better-plated strip). Past 1e4 the strip is all but open: say open_circuit.
RESISTANCE_FACTOR_RANGE = (0.01, 1.0e4)
#: Dehydration rate (1/s): the strip's water, and with it its bending, falls as
#: exp(-rate t). 1/s empties it in seconds; a strip in room air loses its water over
#: minutes (rates near 1e-3 to 1e-2 1/s).
DEHYDRATION_RATE_RANGE_PER_S = (0.0, 1.0)
#: Delay of the phase-voltage commands (s).
COMMAND_DELAY_RANGE_S = (0.0, 10.0)

# ---------------------------------------------------------------------------------------
# Where the nodes' and tools' own settings may lie (not physics: rates, timeouts, sizes).
# Every numeric parameter range of ipmc_motor_ros/settings/ is one of these or one above
# (test/settings/test_schema.py checks that no settings field writes a number of its own).

# The nodes' rates and clocks.
#: sim_node's state publish rate and driver_node's control rate (Hz, simulated or ROS
#: time): above 1 kHz the single-threaded executor cannot keep up (docs/nodes.md).
PUBLISH_RATE_RANGE_HZ = (1.0, 1000.0)
CONTROL_RATE_RANGE_HZ = (1.0, 1000.0)
#: Marker rate (Hz of wall time; 0 = off): a viewer aid, at most a screen's refresh.
VIEW_RATE_RANGE_HZ = (0.0, 60.0)
#: Simulated over wall time (0 = as fast as possible).
REAL_TIME_FACTOR_RANGE = (0.0, 1000.0)
#: A watchdog or a wait (s; 0 = off): an hour at most.
TIMEOUT_RANGE_S = (0.0, 3600.0)
#: sim_node refuses a phase voltage beyond this outright (V; >= max_voltage).
REJECT_VOLTAGE_RANGE_V = (0.0, 100.0)
#: A random seed (the positive range of a 32-bit integer).
SEED_RANGE = (0, 2**31 - 1)
#: driver_node's position commands, either sign (rad).
POSITION_COMMAND_RANGE_RAD = (0.0, 1.0e6)
#: The phase order (+1 or -1; step 2).
PHASE_ORDER_RANGE = (-1, 1)

# The live view (Foxglove WebSocket).
#: A TCP port (0 = any free one).
PORT_RANGE = (0, 65535)
#: State messages per second at most (Hz of wall time).
LIVE_RATE_RANGE_HZ = (1.0, 1000.0)
#: 3D scene updates per second at most (Hz of wall time).
LIVE_SCENE_RATE_RANGE_HZ = (0.1, 60.0)

# The recorder and the replay.
#: Uncompressed chunk size (bytes): 4 KiB to 64 MiB.
CHUNK_SIZE_RANGE_BYTES = (4096, 64 << 20)
#: Bytes of one .mcap before the bag splits (0 = never): up to 1 TiB.
FILE_SIZE_RANGE_BYTES = (0, 1 << 40)
#: Time between the recorder's looks for new topics (s).
DISCOVERY_PERIOD_RANGE_S = (0.01, 60.0)
#: Subscription history depth (messages).
QUEUE_DEPTH_RANGE = (1, 100000)
#: A run's length or an offset into one (s; 0 = no limit or none): about 30 years.
RUN_LENGTH_RANGE_S = (0.0, 1.0e9)
#: Time between progress lines (s; 0 = none): a day at most.
STATUS_PERIOD_RANGE_S = (0.0, 86400.0)
#: Replay speed factor and /clock rate.
REPLAY_RATE_RANGE = (0.001, 1000.0)
CLOCK_RATE_RANGE_HZ = (0.001, 1000.0)
#: Wait before the replay starts (s).
REPLAY_DELAY_RANGE_S = (0.0, 60.0)

#: The invariant: no strip ever deeper than this into the rotor (m). The contact model
#: holds it (tests, benchmarks); sim_node warns and characterisation refuses beyond it.
PENETRATION_LIMIT_M = 1.0e-6
