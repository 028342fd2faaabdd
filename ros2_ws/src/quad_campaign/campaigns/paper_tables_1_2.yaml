description: Paper Tables 1-2 and Fig. 8 - six planners x 100 seeds at the paper's budgets plus an equal-budget row each, on every bundled map and the held-out test split.
differs_from_paper: >-
  The paper plans on one MATLAB environment with its own cost scale; here quadstack's cost (eq.
  18 normalised: 1.0 is the straight line's length), so compare ratios and gaps to the best-known
  cost (cost_gap), not absolute costs. MAPS - held out (quad_planner's test split, never tuned
  on; every reported number comes from these): baffles, decoy, ridge and generated/test/0..19.
  Not held out: default (where the settings were first tuned), hills, small, empty (reported
  only as such); the train split (generated/train/*) is for tuning (bench/tune_planner.py) and
  is not planned here. Budgets are Table 3's (MaxIt 50; nPop 120 PSO / DAMT-PSO / GA, 150
  AISL-PSO, 180 HAMT-AISL-PSO, 80 ants ACO); the "@9000" rows give every other algorithm
  HAMT-AISL-PSO's population (180 x 50 = 9000 evaluations, the equal budget; the nfev column
  shows what each really used). Seeds are shared across rows (seed = seed index). Costs and
  lengths are over successful plans only; the success table counts the failures. The pooled
  held-out tables use cost_gap (cost / the map's best-known cost - 1, see bench/best_known.py)
  so that every map weighs alike.
kind: plan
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
    - default    # not held out: the settings were first tuned here
    - hills
    - small
    - empty
  row:
    cases:
      hamt_aisl_pso: {algorithm: hamt_aisl_pso}
      damt_pso: {algorithm: damt_pso}
      aisl_pso: {algorithm: aisl_pso}
      pso: {algorithm: pso}
      ga: {algorithm: ga}
      aco: {algorithm: aco}
      damt_pso@9000: {algorithm: damt_pso, population_size: 180}
      aisl_pso@9000: {algorithm: aisl_pso, population_size: 180}
      pso@9000: {algorithm: pso, population_size: 180}
      ga@9000: {algorithm: ga, population_size: 180}
      aco@9000: {algorithm: aco, population_size: 180}
seeds: {count: 100, base: 0}
metrics: [cost, cost_gap, length, planning_time, nfev, success]
tables:
  - name: "Held-out maps pooled (test split): gap to the best-known cost, paper budgets and equal budget (successful plans)"
    rows: [row]
    metrics: [cost_gap, cost, length]
    where: {split: test, success: true}
  - name: "Held-out maps pooled: success rate"
    rows: [row]
    metrics: [success]
    where: {split: test}
  - name: "Table 1: path cost (successful plans)"
    rows: [row]
    cols: [map]
    metrics: [cost]
    where: {success: true}
  - name: "Table 2: smoothed path length, m (successful plans)"
    rows: [row]
    cols: [map]
    metrics: [length]
    where: {success: true}
  - name: "Table 3: wall time per plan (s), objective evaluations, success rate"
    rows: [row]
    cols: [map]
    metrics: [planning_time, nfev, success]
ratios:
  - name: "HAMT-AISL-PSO / PSO mean cost (paper: 5247.42 / 7015.12 = 0.748)"
    metric: cost
    numerator: {row: hamt_aisl_pso}
    denominator: {row: pso}
    by: [map]
    where: {success: true}
  - name: "HAMT-AISL-PSO / PSO mean length (paper: 959.48 / 1206.17 = 0.795)"
    metric: length
    numerator: {row: hamt_aisl_pso}
    denominator: {row: pso}
    by: [map]
    where: {success: true}
  - name: "HAMT-AISL-PSO / PSO at equal budget, mean cost"
    metric: cost
    numerator: {row: hamt_aisl_pso}
    denominator: {row: pso@9000}
    by: [map]
    where: {success: true}
tests:
  - name: "Held-out maps pooled: gap to best-known against HAMT-AISL-PSO"
    metric: cost_gap
    factor: row
    baseline: hamt_aisl_pso
    methods: [welch, mannwhitney]
    where: {success: true, split: test}
  - name: "Cost against HAMT-AISL-PSO"
    metric: cost
    factor: row
    baseline: hamt_aisl_pso
    by: [map]
    methods: [welch, mannwhitney]
    where: {success: true}
figures:
  - {type: box, name: cost_box, metric: cost, x: row, by: [map], where: {success: true}}
  - {type: box, name: length_box, metric: length, x: row, by: [map], where: {success: true}}
  - {type: curve, name: fig8_convergence, metric: convergence, group: row, by: [map],
     where: {row: [hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco]}}
