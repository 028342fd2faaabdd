description: HAMT-AISL-PSO ablation - without the actor-critic, without the Q-learned topology, without both, with one fixed topology; equal budget, 50 seeds per map, significance tests.
differs_from_paper: >-
  Not in the paper, which credits both learners without switching them off. Every variant
  runs at the paper budget (nPop 180, MaxIt 50: equal evaluations) with the same seeds.
  no_actor_critic holds the actor at its prior schedule (adapt_parameters false);
  no_q_topology keeps each subswarm's topology except for Alg. 1's diversity / stagnation
  rules (learn_topology false); fixed_ring uses the RING topology throughout (both rules
  silenced: the diversity rule also picks RING, the stagnation rule never fires). MAPS - held
  out (quad_planner's test split, never tuned on; the reported claims): baffles, decoy, ridge
  and generated/test/0..19. Not held out, reported only as such: default, hills, small (the
  empty map is left out: its optimum is the straight line for every variant). The pooled
  table and tests use cost_gap (cost / the map's best-known cost - 1) so maps weigh alike.
kind: plan
settings:
  algorithm: hamt_aisl_pso
factors:
  map:   # held out (the test split) first, then the bundled maps that are not held out
    - baffles
    - decoy
    - ridge
    - generated/test/0
    - generated/test/1
    - generated/test/2
    - generated/test/3
    - generated/test/4
    - generated/test/5
    - generated/test/6
    - generated/test/7
    - generated/test/8
    - generated/test/9
    - generated/test/10
    - generated/test/11
    - generated/test/12
    - generated/test/13
    - generated/test/14
    - generated/test/15
    - generated/test/16
    - generated/test/17
    - generated/test/18
    - generated/test/19
    - default
    - hills
    - small
  variant:
    cases:
      full: {}
      no_actor_critic: {adapt_parameters: false}
      no_q_topology: {learn_topology: false}
      neither: {adapt_parameters: false, learn_topology: false}
      fixed_ring: {learn_topology: false, initial_topologies: [ring], subswarm_stagnation: 1000}
seeds: {count: 50, base: 0}
metrics: [cost, cost_gap, length, planning_time, success]
tables:
  - name: "Held-out maps pooled (test split): gap to the best-known cost by variant (successful plans)"
    rows: [variant]
    metrics: [cost_gap, cost, length]
    where: {split: test, success: true}
  - name: "Held-out maps pooled: success rate"
    rows: [variant]
    metrics: [success]
    where: {split: test}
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
  - name: "Held-out maps pooled: each ablation's gap to best-known against the full algorithm"
    metric: cost_gap
    factor: variant
    baseline: full
    methods: [welch, mannwhitney]
    where: {success: true, split: test}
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
