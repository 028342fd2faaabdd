# quad_planner "ridge" map: a ridge of columns across the route with three passes.
#
# World frame "world", ENU, metres.  Map box 1000 m x 1000 m, altitude 0-200 m; flight is
# limited to z in [10, 150] m.  Start (100, 120, 20), goal (760, 780, 40): 933.6 m apart in a
# straight line, which runs through three columns almost centrally: the pillars at (271, 279)
# and (590, 619) and the ridge column at (431, 455).
#
# All 18 obstacles are dome-cylinders of radius 45-55 m with a 160 m body, taller than the
# 150 m flight ceiling at their full radius: flying over any of them is impossible and the
# problem is planar.  The ridge runs along x + y ~ 880 from the western to the southern edge
# of the box, neighbours closer than their radii plus twice the 10 m safety margin, except
# for three passes: south-east of the line (near (568, 312)), north-west of it (near
# (168, 712)) and far south-east (near (780, 100)).  The passes are three homotopy classes;
# their shortest routes clearing every column by the margin (planar, quad_planner.free_space,
# checked by test/test_maps.py) are
#   pass near (568, 312)   982.4 m  (1.052 x the straight line; the best route)
#   pass near (168, 712)  1151.3 m  (+17.2 %)
#   pass near (780, 100)  1310.4 m  (+33.4 %)
# and the pillars on the line and the scattered columns split them further.
name: ridge
bounds_min: [0.0, 0.0, 0.0]
bounds_max: [1000.0, 1000.0, 200.0]
start: [100.0, 120.0, 20.0]
goal: [760.0, 780.0, 40.0]
z_min: 10.0                    # m, flight floor
z_max: 150.0                   # m, flight ceiling (below every column's 160 m body)
n_waypoints: 12                # paper n: all path points incl. start and goal
safety_margin: 10.0            # m, threat grows inside this clearance
weight_length: 1.0             # a in eq. 18 (length normalised by |goal - start|)
weight_threat: 1.0             # b in eq. 18
max_turn_angle_deg: 45.0       # per segment, heading change
max_climb_angle_deg: 30.0      # per segment, |elevation angle|
max_initial_heading_deg: 90.0  # first segment vs. the bearing of the goal
# Best known: cost 1.05458 (eq. 18 as implemented; 1.0 = the straight line's length), smoothed
# length 985.7 m, the best of HAMT-AISL-PSO and PSO at 10x the paper's iterations over seeds 0-9
# (HAMT-AISL-PSO seed 5); reproduce with
#   python bench/best_known.py --map ridge --factor 10 --seeds 10
best_known:
  cost: 1.05458
  length: 985.7
  how: "best of hamt_aisl_pso, pso at 10x the paper iterations, seeds 0-9 (hamt_aisl_pso seed 5): python bench/best_known.py --map ridge --factor 10 --seeds 10"
obstacles:
  # the ridge (along x + y ~ 880)
  - {kind: cylinder, center: [0, 914, 0], radius: 53, height: 160}
  - {kind: cylinder, center: [31, 844, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [101, 777, 0], radius: 52, height: 160}
  - {kind: cylinder, center: [242, 641, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [301, 575, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [366, 514, 0], radius: 51, height: 160}
  - {kind: cylinder, center: [431, 455, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [495, 391, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [639, 234, 0], radius: 55, height: 160}
  - {kind: cylinder, center: [701, 170, 0], radius: 53, height: 160}
  - {kind: cylinder, center: [854, 25, 0], radius: 54, height: 160}
  - {kind: cylinder, center: [919, 0, 0], radius: 55, height: 160}
  # pillars on the straight line
  - {kind: cylinder, center: [271, 279, 0], radius: 46, height: 160}
  - {kind: cylinder, center: [590, 619, 0], radius: 50, height: 160}
  # scattered columns
  - {kind: cylinder, center: [210, 520, 0], radius: 48, height: 160}
  - {kind: cylinder, center: [640, 420, 0], radius: 47, height: 160}
  - {kind: cylinder, center: [520, 860, 0], radius: 50, height: 160}
  - {kind: cylinder, center: [880, 330, 0], radius: 45, height: 160}
