# driver_node parameters: the single source of its defaults (the node reads this shipped
# file for its declared defaults; a user file given with --ros-args --params-file overrides
# any subset). Ranges and choices are in ipmc_motor_ros/driver_node.py (ParamSpec).
# Write doubles with a dot (1.0, not 1): ROS refuses an integer for a double parameter.
# The defaults are the paper's drive (eq 7, U = 1.0 V, Ts = 12.5 s): no command needed.
driver_node:
  ros__parameters:
    mode: open_loop               # open_loop | closed_loop (encoder commutation)
    command: velocity             # velocity | position (velocity_command / position_command)
    amplitude: 1.0                # V
    period: 12.5                  # s, Ts of eq (7): two 90-degree stages per period
    min_period: 11.0              # s, shortest period a velocity command may ask for (open
                                  # loop at 1 V loses steps below Ts = 9.6 s: README)
    phase_offsets: [0.0, 3.141592653589793, 3.141592653589793, 0.0]   # rad, phi_1..phi_4
    direction: 1                  # +1 or -1 (phase order)
    ramp_time: 0.0                # s of amplitude ramp-in at start
    max_voltage: 2.5              # V, output clamp (the highest voltage the paper uses)
    control_rate: 100.0           # Hz on the ROS clock (use_sim_time:=true follows /clock)
    model_config: paper_stepping  # the motor the closed loop commutates for (= the sim's)
    max_speed: 0.5                # rad/s, largest |velocity_command|; closed-loop speed clamp
    # closed loop (model/drive.py ClosedLoopDrive): last-stage servo and commutation
    kp: 1.5                       # V/rad
    ki: 0.1                       # V/(rad s)
    kd: 4.0                       # V s/rad
    advance: 0.0                  # rad, commutation advance
    handoff_overlap: 1.0          # s, previous pushers keep pushing after a switch
    max_position: 10000.0         # rad, largest |position_command| accepted
    encoder_timeout: 0.5          # s without an encoder reading in closed loop -> 0 V
    start_enabled: true           # read-only
