# quad_planner small map for fast tests: 200 m x 200 m x 60 m, seven obstacles
# (2 hemispheres of radius 25-30 m, 5 dome-cylinders of radius 14-22 m; tops
# 25-63 m) of which three block the straight start -> goal line (230 m); there
# are corridors on both sides of it and over the low domes.  n_waypoints = 8
# keeps the search small.  World frame ENU, metres; flight z in [2, 50] m.
name: small
bounds_min: [0.0, 0.0, 0.0]
bounds_max: [200.0, 200.0, 60.0]
start: [20.0, 20.0, 5.0]
goal: [185.0, 180.0, 12.0]
z_min: 2.0
z_max: 50.0
n_waypoints: 8
safety_margin: 3.0
weight_length: 1.0
weight_threat: 1.0
max_turn_angle_deg: 60.0
max_climb_angle_deg: 30.0
max_initial_heading_deg: 90.0
obstacles:
  - {kind: cylinder,   center: [70, 75, 0], radius: 22, height: 40}
  - {kind: hemisphere, center: [110, 110, 0], radius: 30}
  - {kind: cylinder,   center: [145, 140, 0], radius: 18, height: 45}
  - {kind: cylinder,   center: [120, 55, 0], radius: 20, height: 35}
  - {kind: hemisphere, center: [55, 140, 0], radius: 25}
  - {kind: cylinder,   center: [165, 90, 0], radius: 14, height: 40}
  - {kind: cylinder,   center: [95, 170, 0], radius: 16, height: 42}
