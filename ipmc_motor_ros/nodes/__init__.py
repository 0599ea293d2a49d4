"""The nodes: ROS glue over the model, the settings and the ROS layer's pieces.

``sim_node``: the simulated motor; ``driver_node``: its drive electronics; each also as a
lifecycle (managed) executable (``*_lifecycle_node``: the same class, not configuring
itself); ``recorder_node`` and ``replay_node``: MCAP bags; ``entry``: their console scripts.
Nothing here is imported by the CLI (``ipmc-motor replay`` and the demo run the nodes as
processes). See docs/architecture.md.
"""
