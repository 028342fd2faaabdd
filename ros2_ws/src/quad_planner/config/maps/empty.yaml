# quad_planner empty map: the default map's box, start and goal without
# obstacles.  The optimum is the straight line (891 m); tests use it to check
# that every optimiser finds it.  World frame ENU, metres.
name: empty
bounds_min: [0.0, 0.0, 0.0]
bounds_max: [1000.0, 1000.0, 200.0]
start: [100.0, 100.0, 20.0]
goal: [740.0, 720.0, 40.0]
z_min: 10.0
z_max: 180.0
n_waypoints: 12
safety_margin: 10.0
weight_length: 1.0
weight_threat: 1.0
max_turn_angle_deg: 45.0
max_climb_angle_deg: 30.0
max_initial_heading_deg: 90.0
obstacles: []
