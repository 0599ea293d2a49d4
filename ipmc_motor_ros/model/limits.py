"""The model's limits, in one place (no imports: the nodes read them for their ranges).

Each is where the model stops being valid or accurate; the config loaders, the
simulators' argument checks and the ROS parameter ranges derive from these.
"""

#: Physics time step (s). The contact candidates are found at the start of a step within
#: 0.2 mm of touching: at 10 ms a strip tip at its fastest (about 5 mm/s) moves 50 um in a
#: step, well inside that margin, and the Heun step's error (2e-7 of the peak at 1 ms,
#: growing as h^2) stays below 1e-4. Below 10 us nothing is gained.
TIME_STEP_RANGE_S = (1.0e-5, 1.0e-2)
#: Teeth on a motor's rotor (at least one to push).
N_TEETH_RANGE = (1, 64)
