"""The physics of the IPMC motor: numpy/scipy/scikit-fem/numba only, never ROS."""
