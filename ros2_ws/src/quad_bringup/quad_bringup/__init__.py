"""quad_bringup: start the quadstack graph, record it to MCAP, replay it in Rerun.

Executables (``ros2 run quad_bringup <name>``): ``mission`` (the orchestrator, mission_cli),
``recorder`` (the MCAP recorder node), ``replay`` (Rerun conversion and figures, replay_cli).
Scenario files and Rerun layouts live in the package's share folder (``paths``).

Everything here imports without rclpy; the recorder node and the orchestrator's probe import
it when they run.
"""
