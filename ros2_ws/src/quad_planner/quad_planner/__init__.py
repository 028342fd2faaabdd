"""quad_planner: pure-numpy core of the 3D quadrotor path planner.

Modules: :mod:`.problem` (map, obstacles, scenarios, validation and error
codes), :mod:`.encoding` (spherical-coordinate path encoding), :mod:`.cost`
(vectorised path cost, the optimisers' Objective), :mod:`.smoothing` (cubic
B-spline), :mod:`.planning` (``plan()``) and :mod:`.optimizers` (registry).
These core modules never import rclpy; only the nodes (``planner_node``,
``plan_client``) do, and importing this package imports no node.
"""
