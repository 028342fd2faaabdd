# Planner retuning protocol (issue 12, item 1): one protocol, one budget, every algorithm.
# Run: nice -n 10 python bench/tune_planner.py            (reads this file; --help)
#
# Maps: the train split only (config/map_splits.yaml): candidates are scored on
# generated/train/0 .. search.maps - 1, the winner is confirmed against the current defaults
# on the next confirm.maps train maps with other seeds. No held-out map is ever planned here.
# Budget: every plan at the equal evaluation budget (HAMT-AISL-PSO's 180 x 50 = 9000
# evaluations; ACO 180 ants), every algorithm the same number of candidates and plans.
# Score: mean over maps x seeds of cost / lower bound, the lower bound being
# quad_planner.free_space.path_length_lower_bound / straight-line distance (no path's cost
# is below it), so that every map weighs the same; a failed plan scores max(its ratio, 1.5).
# Candidates: candidate 0 is the algorithm's current Config defaults, the rest are drawn
# uniformly in the box below (integers: uniform over the whole numbers of [low, high]) from
# numpy.random.default_rng(search.seed + index of the algorithm in this file).
# Adoption: the winner becomes the Config default only if its confirmation mean is lower
# than the defaults' with a paired Wilcoxon signed-rank p < confirm.alpha.
budget: {max_iterations: 50, population_size: 180}
failure_score: 1.5
search: {candidates: 32, maps: 12, seeds: 3, seed: 12}
confirm: {maps: 20, seeds: 3, first_seed: 100, alpha: 0.05}
box:
  hamt_aisl_pso:
    scale_inertia_prior: true        # the actor's prior inertia follows [w_min, w_max]
    n_subswarms: {int: [2, 8]}
    w_min: [0.1, 0.4]
    w_max: [0.6, 0.95]
    velocity_clamp: [0.05, 0.3]
    diversity_threshold: [0.04, 0.3]
    subswarm_stagnation: {int: [2, 8]}
    migration_interval: {int: [2, 8]}
    restart_stagnation: {int: [4, 16]}
    restart_fraction: [0.1, 0.5]
    levy_flight_scale: [0.01, 0.1]
    primary_strategy_fraction: [0.3, 0.8]
    actor_lr: [0.01, 0.2]
    exploration_std: [0.02, 0.3]
    q_learning_rate: [0.05, 0.5]
    q_epsilon: [0.02, 0.3]
  damt_pso:
    n_subswarms: {int: [2, 8]}
    regroup_period: {int: [2, 10]}
    w_start: [0.6, 1.0]
    w_end: [0.1, 0.55]
    c1: [0.5, 2.5]
    c2: [0.5, 2.5]
    velocity_clamp: [0.05, 0.4]
    stagnation_limit: {int: [2, 8]}
  aisl_pso:
    w_start: [0.6, 1.0]
    w_end: [0.1, 0.55]
    c1: [0.5, 2.5]
    c2: [0.5, 2.5]
    comprehensive_c: [0.5, 2.5]
    velocity_clamp: [0.05, 0.4]
    levy_flight_scale: [0.01, 0.1]
    strategy_reselect_probability: [0.1, 0.9]
  pso:
    c1: [0.5, 2.5]
    c2: [0.5, 2.5]
    w_start: [0.6, 1.0]
    w_end: [0.1, 0.55]
    velocity_fraction: [0.05, 0.5]
  ga:
    tournament_size: {int: [2, 6]}
    crossover_rate: [0.6, 1.0]
    sbx_eta: [2.0, 30.0]
    mutation_eta: [5.0, 50.0]
    n_elite: {int: [1, 6]}
  aco:
    levels: {int: [5, 15]}
    evaporation: [0.1, 0.7]
    alpha: [0.5, 2.0]
    n_deposit: {int: [5, 40]}
    elite_weight: [1.0, 4.0]
    tau_min: [0.001, 0.1]
