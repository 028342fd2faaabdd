description: HAMT-AISL-PSO ablation - without the actor-critic, without the Q-learned topology, without both, with one fixed topology; equal budget, 50 seeds per map, significance tests.
differs_from_paper: >-
  Not in the paper, which credits both learners without switching them off. Every variant
  runs at the paper budget (nPop 180, MaxIt 50: equal evaluations) with the same seeds.
  no_actor_critic holds the actor at its prior schedule (adapt_parameters false);
  no_q_topology keeps each subswarm's topology except for Alg. 1's diversity / stagnation
  rules (learn_topology false); fixed_ring uses the RING topology throughout (both rules
  silenced: the diversity rule also picks RING, the stagnation rule never fires). Maps: default,
  hills, small and the held-out test maps baffles, decoy, ridge (quad_planner's test split,
  never tuned on); the empty map is left out (its optimum is the straight line for every
  variant). For the generated test maps too: map: {map_split: test}.
kind: plan
settings:
  algorithm: hamt_aisl_pso
factors:
  map: [default, hills, small, baffles, decoy, ridge]
  variant:
    cases:
      full: {}
      no_actor_critic: {adapt_parameters: false}
      no_q_topology: {learn_topology: false}
      neither: {adapt_parameters: false, learn_topology: false}
      fixed_ring: {learn_topology: false, initial_topologies: [ring], subswarm_stagnation: 1000}
seeds: {count: 50, base: 0}
metrics: [cost, length, planning_time, success]
tables:
  - name: "Cost by variant and map (successful plans)"
    rows: [variant]
    cols: [map]
    metrics: [cost, length]
    where: {success: true}
  - name: "Time per plan and success rate"
    rows: [variant]
    cols: [map]
    metrics: [planning_time, success]
ratios:
  - name: "no_actor_critic / full, mean cost"
    metric: cost
    numerator: {variant: no_actor_critic}
    denominator: {variant: full}
    by: [map]
    where: {success: true}
  - name: "no_q_topology / full, mean cost"
    metric: cost
    numerator: {variant: no_q_topology}
    denominator: {variant: full}
    by: [map]
    where: {success: true}
tests:
  - name: "Each ablation against the full algorithm"
    metric: cost
    factor: variant
    baseline: full
    by: [map]
    methods: [welch, mannwhitney]
    where: {success: true}
figures:
  - {type: box, name: cost_box, metric: cost, x: variant, by: [map], where: {success: true}}
  - {type: curve, name: convergence, metric: convergence, group: variant, by: [map]}
