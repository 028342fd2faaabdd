# quad_planner "baffles" map: two walls of columns across the route, each with two gaps.
#
# World frame "world", ENU, metres.  Map box 1000 m x 1000 m, altitude 0-200 m; flight is
# limited to z in [10, 150] m.  Start (60, 470, 25), goal (950, 530, 45): 892.2 m apart in a
# straight line, which runs through three columns almost centrally: (331, 497) in wall A,
# (488, 503) between the walls and (650, 512) in wall B.
#
# All 25 obstacles are dome-cylinders of radius 45-57 m with a 160 m body, i.e. taller than
# the 150 m flight ceiling at their full radius: flying over any of them is impossible and
# the problem is planar.  Wall A (x ~ 330) and wall B (x ~ 650) run from the southern to
# the northern edge of the box with neighbours closer than their radii plus twice the 10 m
# safety margin, so the only ways through are their gaps: A south (y ~ 300) and A north
# (y ~ 765), B south (y ~ 390) and B north (y ~ 875).  The four gap combinations are four
# homotopy classes; their shortest routes clearing every column by the margin (planar,
# quad_planner.free_space, checked by test/test_maps.py) are
#   A south + B south   949.0 m  (1.064 x the straight line; the best route)
#   A north + B south  1142.1 m  (+20.4 %)
#   A north + B north  1165.8 m  (+22.9 %)
#   A south + B north  1354.3 m  (+42.7 %)
# and the columns between and beside the walls split these further.  A search that settles
# on the gap nearest to its first guess ends 20-43 % above the best route.
name: baffles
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
# Best known: cost 1.06436 (eq. 18 as implemented; 1.0 = the straight line's length), smoothed
# length 949.9 m, the best of HAMT-AISL-PSO and PSO at 10x the paper's iterations over seeds 0-9
# (HAMT-AISL-PSO seed 1); reproduce with
#   python bench/best_known.py --map baffles --factor 10 --seeds 10
best_known:
  cost: 1.06436
  length: 949.9
  how: "best of hamt_aisl_pso, pso at 10x the paper iterations, seeds 0-9 (hamt_aisl_pso seed 1): python bench/best_known.py --map baffles --factor 10 --seeds 10"
obstacles:
  # wall A (x ~ 330)
  - {kind: cylinder, center: [325, 10, 0], radius: 52, height: 160}
  - {kind: cylinder, center: [333, 102, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [322, 190, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [328, 405, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [331, 497, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [326, 590, 0], radius: 52, height: 160}
  - {kind: cylinder, center: [334, 682, 0], radius: 47, height: 160}
  - {kind: cylinder, center: [327, 845, 0], radius: 53, height: 160}
  - {kind: cylinder, center: [332, 935, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [326, 1000, 0], radius: 45, height: 160}
  # wall B (x ~ 650)
  - {kind: cylinder, center: [648, 0, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [655, 88, 0], radius: 53, height: 160}
  - {kind: cylinder, center: [646, 180, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [652, 270, 0], radius: 51, height: 160}
  - {kind: cylinder, center: [650, 512, 0], radius: 56, height: 160}
  - {kind: cylinder, center: [656, 607, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [647, 700, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [653, 778, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [651, 975, 0], radius: 55, height: 160}
  # between and beside the walls
  - {kind: cylinder, center: [488, 503, 0], radius: 57, height: 160}
  - {kind: cylinder, center: [492, 170, 0], radius: 52, height: 160}
  - {kind: cylinder, center: [486, 815, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [180, 760, 0], radius: 45, height: 160}
  - {kind: cylinder, center: [815, 230, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [820, 720, 0], radius: 46, height: 160}
