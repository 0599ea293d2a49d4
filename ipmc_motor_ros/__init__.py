"""ipmc_motor_ros: a simulated IPMC rotary motor exposed as a ROS 2 drive.

``ipmc_motor_ros.model`` holds the physics (numpy/scipy/scikit-fem/numba, no ROS); the
node modules next to it are thin ROS 2 layers over it.
"""

__version__ = '0.1.0'
