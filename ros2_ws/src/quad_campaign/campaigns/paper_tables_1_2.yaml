description: Paper Tables 1-2 and Fig. 8 - six planners x 100 seeds at the paper's budgets plus an equal-budget row each, on every bundled map.
differs_from_paper: >-
  The paper plans on one MATLAB environment with its own cost scale; here every bundled map
  (default, hills, small, empty, and the held-out test maps baffles, decoy, ridge that no
  setting was tuned on) and quadstack's cost (eq. 18 normalised: 1.0 is the straight
  line's length), so compare ratios (HAMT / PSO), not absolute costs. Budgets are Table 3's
  (MaxIt 50; nPop 120 PSO / DAMT-PSO / GA, 150 AISL-PSO, 180 HAMT-AISL-PSO, 80 ants ACO);
  the "@9000" rows give every other algorithm HAMT-AISL-PSO's population (180 x 50 = 9000
  evaluations; the nfev column shows what each really used). Seeds are shared across rows
  (seed = seed index). Costs and lengths are over successful plans only; the success table
  counts the failures.
kind: plan
factors:
  map: [default, hills, small, empty, baffles, decoy, ridge]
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
metrics: [cost, length, planning_time, nfev, success]
tables:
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
