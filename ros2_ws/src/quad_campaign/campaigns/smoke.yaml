description: A few trials of each kind (plan, track, mission) in under a minute on 2 cores; the tests run it.
differs_from_paper: >-
  Not a paper experiment: tiny planner budgets (10 iterations x 30 particles) on the small map,
  10 s spirals, and one 4 s mission of the whole ROS graph (quad_bringup's smoke scenario), so
  that every part of the engine (all kinds, seeds, tables, ratios, tests, figures) is exercised
  quickly.
factors:
  job:                  # one factor sets the kind and its parameters per case
    cases:
      pso: {kind: plan, map: small, algorithm: pso, max_iterations: 10, population_size: 30}
      hamt_aisl_pso: {kind: plan, map: small, algorithm: hamt_aisl_pso, max_iterations: 10,
                      population_size: 30}
      pid: {kind: track, controller: pid, noise: mocap,
            spiral: {duration: 10.0, ramp_time: 2.0, turns: 1.0}}
      ladrc: {kind: track, controller: ladrc, noise: mocap,
              spiral: {duration: 10.0, ramp_time: 2.0, turns: 1.0}}
      mission: {kind: mission, scenario: smoke, controller: ladrc}
seeds: {count: 4, base: 0}
metrics: [cost, length, mae_x, mae_y, rmse_z, itae_x]
tables:
  - name: Planner
    rows: [job]
    metrics: [cost, length, nfev]
    where: {kind: plan}
  - name: Tracking
    rows: [job]
    metrics: [mae_x, mae_y, mae_z, itae_x, pulse_peak_max]
    where: {kind: track}
  - name: Whole graph
    rows: [job]
    metrics: [mae_x, mae_y, mae_z, sim_time, real_time_factor]
    where: {kind: mission}
ratios:
  - name: HAMT-AISL-PSO / PSO mean cost
    metric: cost
    numerator: {job: hamt_aisl_pso}
    denominator: {job: pso}
tests:
  - name: LADRC vs PID
    metric: mae_x
    factor: job
    baseline: pid
    where: {kind: track}
figures:
  - {type: box, metric: cost, x: job, where: {kind: plan}}
  - {type: curve, metric: convergence, group: job, where: {kind: plan}}
