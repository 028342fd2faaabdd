description: Paper Figs. 10-14 - HAMT-AISL-PSO over n_subswarms 2-8 x 12 inertia-weight ranges around [0.2, 0.8] x 30 seeds on every held-out map.
differs_from_paper: >-
  The paper does not print its grid; this one crosses n_subswarms 2..8 with w_min in
  {0.1, 0.2, 0.3, 0.4} x w_max in {0.7, 0.8, 0.9} (its default [0.2, 0.8] in the middle) at
  the paper budget (nPop 180, MaxIt 50) with quadstack's cost, on the held-out maps only
  (quad_planner's test split: baffles, decoy, ridge, generated/test/0..19; never tuned on; no
  train map is planned here), pooled by cost_gap (cost / the map's best-known cost - 1) so
  that every map weighs alike. The actor's prior
  inertia schedule is moved into each range (scale_inertia_prior: same relative place as
  0.75 -> 0.30 in [0.2, 0.8]); the paper does not say how its adaptive weights follow the
  range. Time is wall time per plan on this machine (Figs. 13-14 report MATLAB times).
kind: plan
settings:
  algorithm: hamt_aisl_pso
  scale_inertia_prior: true
factors:
  map: {map_split: test}    # held out: baffles, decoy, ridge, generated/test/0..19
  n_subswarms: {start: 2, stop: 8, step: 1}
  inertia:
    zip:
      w_min: [0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.3, 0.3, 0.3, 0.4, 0.4, 0.4]
      w_max: [0.7, 0.8, 0.9, 0.7, 0.8, 0.9, 0.7, 0.8, 0.9, 0.7, 0.8, 0.9]
    labels: ["[0.1, 0.7]", "[0.1, 0.8]", "[0.1, 0.9]", "[0.2, 0.7]", "[0.2, 0.8]", "[0.2, 0.9]",
             "[0.3, 0.7]", "[0.3, 0.8]", "[0.3, 0.9]", "[0.4, 0.7]", "[0.4, 0.8]", "[0.4, 0.9]"]
seeds: {count: 30, base: 0}
metrics: [cost_gap, cost, length, planning_time, success]
tables:
  - name: "Fig. 11: mean gap to best-known by inertia range and n_subswarms (held-out maps pooled, successful plans)"
    rows: [inertia]
    cols: [n_subswarms]
    metrics: [cost_gap]
    where: {success: true}
  - name: "Figs. 12-14: cost, length and time by n_subswarms (all inertia ranges pooled)"
    rows: [n_subswarms]
    metrics: [cost_gap, cost, length, planning_time, success]
    where: {success: true}
  - name: "Gap, length and time by inertia range (all n_subswarms and maps pooled)"
    rows: [inertia]
    metrics: [cost_gap, length, planning_time]
    where: {success: true}
ratios:
  - name: "n_subswarms 5 / 2, mean cost"
    metric: cost
    numerator: {n_subswarms: 5}
    denominator: {n_subswarms: 2}
    where: {success: true}
tests:
  - name: "Gap to best-known of each n_subswarms against the paper's 5, at [0.2, 0.8]"
    metric: cost_gap
    factor: n_subswarms
    baseline: 5
    where: {success: true, inertia: "[0.2, 0.8]"}
figures:
  - {type: heatmap, name: fig11_mean_gap, metric: cost_gap, x: n_subswarms, y: inertia, where: {success: true}}
  - {type: heatmap, name: fig11_std_gap, metric: cost_gap, x: n_subswarms, y: inertia, stat: std, where: {success: true}}
  - {type: factor, name: fig12_gap, metric: cost_gap, factors: [n_subswarms, inertia], where: {success: true}}
  - {type: factor, name: fig13_time, metric: planning_time, factors: [n_subswarms, inertia]}
  - {type: box, name: gap_by_subswarms, metric: cost_gap, x: n_subswarms, where: {success: true, inertia: "[0.2, 0.8]"}}
