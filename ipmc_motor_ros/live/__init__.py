"""The live view: the motor's state on a Foxglove WebSocket, without a ROS install.

``channels`` and ``controls`` are pure (no foxglove, no ROS): the JSON messages of the
plottable channels, shaped as the ROS messages sim_node publishes (so that one layout
plots a live run and a bag alike), and the parameters a client may change with their
checks. ``server`` (imports ``foxglove``) serves them and the 3D scene (``scene``), and is
imported only when a live view is asked for. ``layout`` builds the shipped Foxglove layout
(``config/foxglove_layout.json``). See docs/live.md.
"""
