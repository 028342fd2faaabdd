# quad_planner "decoy" map: two walls of columns whose gap nearest the straight line is a decoy.
#
# World frame "world", ENU, metres.  Map box 1000 m x 1000 m, altitude 0-200 m; flight is
# limited to z in [10, 150] m.  Start (60, 470, 25), goal (950, 530, 45): 892.2 m apart in a
# straight line, which runs through three columns almost centrally: (330, 490) in wall A,
# (490, 500) at the north end of a stub between the walls and (650, 512) in wall B.
#
# All 27 obstacles are dome-cylinders of radius 45-57 m with a 160 m body, taller than the
# 150 m flight ceiling at their full radius: flying over any of them is impossible and the
# problem is planar.  Wall A (x ~ 330) has gaps at y ~ 215 (south) and y ~ 676 (north,
# nearer the line); wall B (x ~ 650) at y ~ 200 (south) and between y ~ 920 and the box's
# northern edge (north); a stub of three columns at x ~ 490 hangs south from the line.
# The gap nearest the line is wall A's north gap, but every route through it is longer
# than the one through both southern gaps.  Shortest routes clearing every column by the
# margin (horizontal, planar, quad_planner.free_space, checked by test/test_maps.py):
#   A south + B south  1104.9 m  (1.238 x the straight line; the best route)
#   A north + B north  1273.2 m  (+15.2 %)
#   A north + B south  1273.6 m  (+15.3 %, east of the stub)
#   A south + B north  1695.5 m  (+53.5 %)
name: decoy
bounds_min: [0.0, 0.0, 0.0]
bounds_max: [1000.0, 1000.0, 200.0]
start: [60.0, 470.0, 25.0]
goal: [950.0, 530.0, 45.0]
z_min: 10.0                    # m, flight floor
z_max: 150.0                   # m, flight ceiling (below every column's 160 m body)
n_waypoints: 12                # paper n: all path points incl. start and goal
safety_margin: 10.0            # m, threat grows inside this clearance
weight_length: 1.0             # a in eq. 18 (length normalised by |goal - start|)
weight_threat: 1.0             # b in eq. 18
max_turn_angle_deg: 45.0       # per segment, heading change
max_climb_angle_deg: 30.0      # per segment, |elevation angle|
max_initial_heading_deg: 90.0  # first segment vs. the bearing of the goal
# Best known: cost 1.24216 (eq. 18 as implemented; 1.0 = the straight line's length), smoothed
# length 1109.9 m, the best of HAMT-AISL-PSO and PSO at 10x the paper's iterations over seeds 0-9
# (HAMT-AISL-PSO seed 8); reproduce with
#   python bench/best_known.py --map decoy --factor 10 --seeds 10
best_known:
  cost: 1.24216
  length: 1109.9
  how: "best of hamt_aisl_pso, pso at 10x the paper iterations, seeds 0-9 (hamt_aisl_pso seed 8): python bench/best_known.py --map decoy --factor 10 --seeds 10"
obstacles:
  # wall A (x ~ 330)
  - {kind: cylinder, center: [327, 0, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [331, 75, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [324, 148, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [329, 282, 0], radius: 52, height: 160}
  - {kind: cylinder, center: [333, 350, 0], radius: 47, height: 160}
  - {kind: cylinder, center: [328, 420, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [330, 490, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [327, 562, 0], radius: 49, height: 160}
  - {kind: cylinder, center: [326, 790, 0], radius: 53, height: 160}
  - {kind: cylinder, center: [332, 875, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [325, 955, 0], radius: 52, height: 160}
  # wall B (x ~ 650)
  - {kind: cylinder, center: [652, 5, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [648, 85, 0], radius: 52, height: 160}
  - {kind: cylinder, center: [651, 318, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [655, 408, 0], radius: 53, height: 160}
  - {kind: cylinder, center: [650, 512, 0], radius: 56, height: 160}
  - {kind: cylinder, center: [646, 602, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [653, 692, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [649, 780, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [652, 860, 0], radius: 50, height: 160}
  # the stub between the walls
  - {kind: cylinder, center: [490, 500, 0], radius: 57, height: 160}
  - {kind: cylinder, center: [492, 420, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [488, 345, 0], radius: 50, height: 160}
  # beside the walls
  - {kind: cylinder, center: [180, 760, 0], radius: 45, height: 160}
  - {kind: cylinder, center: [830, 250, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [820, 720, 0], radius: 46, height: 160}
  - {kind: cylinder, center: [487, 800, 0], radius: 50, height: 160}
