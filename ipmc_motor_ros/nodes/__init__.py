"""The nodes: ROS glue over the model, the settings and the ROS layer's pieces.

``sim_node``: the simulated motor; ``driver_node``: its drive electronics; each also as a
lifecycle (managed) executable (``*_lifecycle_node``: the same class, not configuring
itself); ``recorder_node`` and ``replay_node``: MCAP bags; ``demo``: the main job, the
three nodes as processes. See docs/architecture.md.
"""
