"""The ROS layer shared by the four nodes (needs rclpy and the message packages).

``conversions``: every model <-> message conversion; ``params``: parameter specs,
declaration, shipped defaults and refusals for all nodes; ``runtime``: the shared ``main``
(argument handling, one-line start-up errors, shutdown); ``bag_qos``: QoS profiles and
message classes for the recorder and replay. The model (:mod:`ipmc_motor_ros.model`) and
the bag format (:mod:`ipmc_motor_ros.bag`) never import it.
"""
