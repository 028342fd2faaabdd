# quad_planner hills map: terrain plus obstacles.  1000 m x 1000 m, altitude
# 0-250 m, flight z in [10, 240] m.  The ground is a sum of five Gaussian hills
# (peaks 60-140 m, spread sigma 80-150 m) between start and goal; eight
# obstacles stand at z = 0 in the valleys (where the ground is low they stick
# out, elsewhere the terrain dominates).  World frame ENU, metres.
name: hills
bounds_min: [0.0, 0.0, 0.0]
bounds_max: [1000.0, 1000.0, 250.0]
start: [100.0, 100.0, 40.0]
goal: [880.0, 860.0, 45.0]
z_min: 10.0
z_max: 240.0
n_waypoints: 12
safety_margin: 10.0
weight_length: 1.0
weight_threat: 1.0
max_turn_angle_deg: 45.0
max_climb_angle_deg: 30.0
max_initial_heading_deg: 90.0
terrain:
  hills:
    - {x: 450, y: 450, height: 140, sigma: 120}
    - {x: 300, y: 650, height: 90, sigma: 100}
    - {x: 650, y: 300, height: 100, sigma: 110}
    - {x: 700, y: 650, height: 60, sigma: 80}
    - {x: 250, y: 300, height: 70, sigma: 150}
obstacles:
  - {kind: cylinder,   center: [560, 560, 0], radius: 40, height: 120}
  - {kind: hemisphere, center: [380, 240, 0], radius: 60}
  - {kind: cylinder,   center: [780, 480, 0], radius: 45, height: 90}
  - {kind: hemisphere, center: [520, 800, 0], radius: 70}
  - {kind: cylinder,   center: [200, 480, 0], radius: 40, height: 110}
  - {kind: cylinder,   center: [820, 760, 0], radius: 35, height: 80}
  - {kind: hemisphere, center: [620, 120, 0], radius: 60}
  - {kind: cylinder,   center: [320, 850, 0], radius: 45, height: 100}
