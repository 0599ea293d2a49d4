"""Recorded motor runs: their summary (``analysis``), plots (``plot``) and the actuators'
series an identification fits (``series``).

Reads bags through :mod:`ipmc_motor_ros.bag` (ROS-free, as this package is).
"""
