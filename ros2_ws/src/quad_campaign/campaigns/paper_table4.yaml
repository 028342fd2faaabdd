description: Paper Table 4 - PID / LQR / LADRC (and LADRC's observer variants) on the paper spiral with its four torque pulses; our law and the paper's eq. 38 form; exact and noisy odometry; whole-flight and in-pulse metrics.
differs_from_paper: >-
  The paper's vehicle, spiral speed and pulse set are unpublished; this flies quad_bringup's
  scenarios/tracking/paper_spiral.yaml (3 turns, R 5 m, z 3 -> 10 m in 40 s, four torque pulses, true mass x1.1 and
  inertia x1.15 unknown to the controllers) on quadstack's plant, with quad_control's default gains (PID, LQR and both LADRC observers from one constrained tuning protocol on
  the training set quad_control/config/tuning_flights.yaml, quad_control README "Tuning";
  never this spiral, plant, pulse set or seed). noise none is the paper's ideal
  sensing (deterministic: one flight per controller, n = 1); mocap adds white odometry noise (rotorpy's
  motion-capture densities) over 10 seeds. Two control-law forms: ours (reference velocity and acceleration fed
  forward) and the paper's eq. 38 (feedforward false: the law sees the reference position only), with the same gains
  (tuned with feed-forward). Two extra LADRC rows: the paper's third-order LESO (eqs. 34-35, gains_preset
  full_order_eso, tuned the same way) and observers that ignore the motor lag (an ablation, not tuned). In-pulse
  metrics: windows from each pulse's start to its end + 2 s; recovery = back within 2x the 95th percentile of the
  error norm over the second before the pulse (at least 1 mm).
kind: track
settings:
  scenario: paper_spiral
factors:
  controller:
    cases:
      PID: {controller: pid}
      LQR: {controller: lqr}
      LADRC: {controller: ladrc}
      LADRC full LESO: {controller: ladrc, gains_preset: full_order_eso}
      LADRC no-lag: {controller: ladrc, gains: {eso_actuator_lag: false}}
  form:
    cases:
      ours: {gains: {feedforward: true}}
      paper eq. 38: {gains: {feedforward: false}}
  noise: [none, mocap]
seeds: {count: 10, base: 0}
metrics: [mae_x, mae_y, mae_z, pulse_mae_x, pulse_mae_y, pulse_mae_z, rmse_x, itae_x, pulse_peak_max,
          pulse_recovery_max, crashed]
tables:
  - name: "Table 4, ours: MAE per axis (m), whole flight"
    rows: [controller]
    cols: [noise]
    metrics: [mae_x, mae_y, mae_z]
    where: {form: ours}
  - name: "Table 4, paper eq. 38 form (no feed-forward, same gains): MAE per axis (m), whole flight"
    rows: [controller]
    cols: [noise]
    metrics: [mae_x, mae_y, mae_z]
    where: {form: paper eq. 38}
  - name: "Table 4 in the pulse windows (pulse start to end + 2 s): MAE per axis (m)"
    rows: [controller, form]
    cols: [noise]
    metrics: [pulse_mae_x, pulse_mae_y, pulse_mae_z]
  - name: "Outside the pulse windows: MAE per axis (m)"
    rows: [controller, form]
    cols: [noise]
    metrics: [quiet_mae_x, quiet_mae_y, quiet_mae_z]
  - name: "RMSE, max error, ITAE (ours)"
    rows: [controller]
    cols: [noise]
    metrics: [rmse_x, rmse_y, rmse_z, max_x, max_y, max_z, itae_x, itae_y, itae_z]
    where: {form: ours}
  - name: "Per pulse: peak deviation (m), recovery time (s), mean error norm in the window (m)"
    rows: [controller, form]
    cols: [noise]
    metrics: [pulse1_peak, pulse2_peak, pulse3_peak, pulse4_peak, pulse1_recovery, pulse2_recovery,
              pulse3_recovery, pulse4_recovery, pulse1_mean_error, pulse2_mean_error, pulse3_mean_error,
              pulse4_mean_error, pulses_unrecovered, crashed]
ratios:
  - {name: "LADRC / PID MAE x (paper 0.667)", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [form, noise]}
  - {name: "LADRC / PID MAE y (paper 0.741)", metric: mae_y, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [form, noise]}
  - {name: "LADRC / PID MAE z (paper 0.561)", metric: mae_z, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [form, noise]}
  - {name: "LADRC / LQR MAE x (paper 0.919)", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [form, noise]}
  - {name: "LADRC / LQR MAE y (paper 0.951)", metric: mae_y, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [form, noise]}
  - {name: "LADRC / LQR MAE z (paper 0.681)", metric: mae_z, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [form, noise]}
  - {name: "LADRC / PID in-pulse MAE x", metric: pulse_mae_x, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [form, noise]}
  - {name: "LADRC / LQR in-pulse MAE x", metric: pulse_mae_x, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [form, noise]}
tests:
  - {name: "MAE x against LADRC, noisy odometry", metric: mae_x, factor: controller, baseline: LADRC, by: [form], where: {noise: mocap}}
  - {name: "MAE y against LADRC, noisy odometry", metric: mae_y, factor: controller, baseline: LADRC, by: [form], where: {noise: mocap}}
  - {name: "MAE z against LADRC, noisy odometry", metric: mae_z, factor: controller, baseline: LADRC, by: [form], where: {noise: mocap}}
  - {name: "In-pulse MAE x against LADRC, noisy odometry", metric: pulse_mae_x, factor: controller, baseline: LADRC, by: [form], where: {noise: mocap}}
  - {name: "Peak pulse deviation against LADRC, noisy odometry", metric: pulse_peak_max, factor: controller, baseline: LADRC, by: [form], where: {noise: mocap}}
figures:
  - {type: box, name: mae_x_noisy, metric: mae_x, x: controller, by: [form], where: {noise: mocap}}
  - {type: box, name: pulse_mae_x_noisy, metric: pulse_mae_x, x: controller, by: [form], where: {noise: mocap}}
  - {type: box, name: pulse_peak_noisy, metric: pulse_peak_max, x: controller, by: [form], where: {noise: mocap}}
