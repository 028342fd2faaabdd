# quad_planner default map: a cluttered 3D environment at the paper's scale
# (paper Section 5.2; Tables 1-2 report path lengths of 960-1,200 m).
#
# World frame "world", ENU, metres.  Map box 1000 m x 1000 m, altitude 0-200 m;
# flight is limited to z in [10, 180] m.  Start (100, 100, 20) lies 141 m from
# the south-west corner, goal (740, 720, 40) towards the north-east, 891 m
# apart in a straight line.  24 obstacles stand on the ground (z = 0):
# 7 hemispheres (radius 56-114 m) and 17 dome-cylinders (radius 41-77 m,
# body 55-109 m); tops range from 56 to 168 m.  They were drawn once with a
# fixed seed and then frozen here: centres in [120, 920]^2, at least 25 m
# horizontal gap between any two obstacles and at least 60 m between an
# obstacle and the start or goal.  The straight line crosses four of them
# (the cylinders at (215, 150), (382, 312), (495, 454) and (622, 566)); the
# free corridors give several homotopy classes (south-east along y ~ 60-100 and
# up past (577, 237), through the middle, along the north-west, or over the
# lower domes), so a local search can settle on clearly worse detours: standard
# PSO at the paper budget ends between 1.02 and 1.28 times the straight line.
name: default
bounds_min: [0.0, 0.0, 0.0]
bounds_max: [1000.0, 1000.0, 200.0]
start: [100.0, 100.0, 20.0]
goal: [740.0, 720.0, 40.0]
z_min: 10.0                    # m, flight floor
z_max: 180.0                   # m, flight ceiling
n_waypoints: 12                # paper n: all path points incl. start and goal
safety_margin: 10.0            # m, threat grows inside this clearance
weight_length: 1.0             # a in eq. 18 (length normalised by |goal - start|)
weight_threat: 1.0             # b in eq. 18
max_turn_angle_deg: 45.0       # per segment, heading change
max_climb_angle_deg: 30.0      # per segment, |elevation angle|
max_initial_heading_deg: 90.0  # first segment vs. the bearing of the goal
obstacles:
  - {kind: hemisphere, center: [806, 139, 0], radius: 93}
  - {kind: cylinder,   center: [399, 141, 0], radius: 57, height: 108}
  - {kind: cylinder,   center: [215, 150, 0], radius: 47, height: 109}
  - {kind: cylinder,   center: [577, 237, 0], radius: 54, height: 72}
  - {kind: cylinder,   center: [382, 312, 0], radius: 59, height: 89}
  - {kind: cylinder,   center: [759, 313, 0], radius: 41, height: 86}
  - {kind: hemisphere, center: [180, 317, 0], radius: 62}
  - {kind: cylinder,   center: [874, 343, 0], radius: 47, height: 59}
  - {kind: cylinder,   center: [280, 415, 0], radius: 48, height: 99}
  - {kind: cylinder,   center: [626, 435, 0], radius: 50, height: 59}
  - {kind: cylinder,   center: [495, 454, 0], radius: 44, height: 84}
  - {kind: cylinder,   center: [165, 492, 0], radius: 56, height: 55}
  - {kind: hemisphere, center: [812, 519, 0], radius: 89}
  - {kind: cylinder,   center: [622, 566, 0], radius: 43, height: 71}
  - {kind: cylinder,   center: [349, 617, 0], radius: 77, height: 84}
  - {kind: hemisphere, center: [502, 660, 0], radius: 56}
  - {kind: cylinder,   center: [140, 675, 0], radius: 50, height: 107}
  - {kind: cylinder,   center: [901, 745, 0], radius: 62, height: 106}
  - {kind: cylinder,   center: [263, 749, 0], radius: 43, height: 95}
  - {kind: hemisphere, center: [135, 831, 0], radius: 66}
  - {kind: cylinder,   center: [323, 866, 0], radius: 58, height: 81}
  - {kind: hemisphere, center: [548, 876, 0], radius: 114}
  - {kind: cylinder,   center: [918, 916, 0], radius: 51, height: 56}
  - {kind: hemisphere, center: [771, 918, 0], radius: 64}
