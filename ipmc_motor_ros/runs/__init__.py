"""Recorded motor runs: their time series and summary (``analysis``) and plots (``plot``).

Reads bags through :mod:`ipmc_motor_ros.bag` (ROS-free, as this package is).
"""
