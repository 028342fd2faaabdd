description: Paper Table 4 - PID / LQR / LADRC (and LADRC's observer variants) on the paper spiral with its four torque pulses; exact and noisy odometry.
differs_from_paper: >-
  The paper's vehicle, spiral speed and pulse set are unpublished; this flies quad_bringup's
  scenarios/tracking/paper_spiral.yaml (3 turns, R 5 m, z 3 -> 10 m in 40 s, four torque pulses, true mass x1.1 and
  inertia x1.15 unknown to the controllers) on quadstack's plant, with the gains from
  bench_tracking.py --tune. noise none is the paper's ideal sensing (deterministic: one flight
  per controller, n = 1); mocap adds white odometry noise (rotorpy's motion-capture densities)
  over 10 seeds. Two extra LADRC rows: the paper's third-order LESO (eqs. 34-35, gains_preset
  full_order_eso) and observers that ignore the motor lag.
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
  noise: [none, mocap]
seeds: {count: 10, base: 0}
metrics: [mae_x, mae_y, mae_z, rmse_x, rmse_y, rmse_z, itae_x, pulse_peak_max, pulse_recovery_max, crashed]
tables:
  - name: "Table 4: MAE per axis (m)"
    rows: [controller]
    cols: [noise]
    metrics: [mae_x, mae_y, mae_z]
  - name: "RMSE, max error, ITAE"
    rows: [controller]
    cols: [noise]
    metrics: [rmse_x, rmse_y, rmse_z, max_x, max_y, max_z, itae_x, itae_y, itae_z]
  - name: "Per pulse: peak error norm (m) and recovery time (s)"
    rows: [controller]
    cols: [noise]
    metrics: [pulse1_peak, pulse2_peak, pulse3_peak, pulse4_peak, pulse1_recovery, pulse2_recovery,
              pulse3_recovery, pulse4_recovery, crashed]
ratios:
  - {name: "LADRC / PID MAE x (paper 0.667)", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [noise]}
  - {name: "LADRC / PID MAE y (paper 0.741)", metric: mae_y, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [noise]}
  - {name: "LADRC / PID MAE z (paper 0.561)", metric: mae_z, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [noise]}
  - {name: "LADRC / LQR MAE x (paper 0.919)", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [noise]}
  - {name: "LADRC / LQR MAE y (paper 0.951)", metric: mae_y, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [noise]}
  - {name: "LADRC / LQR MAE z (paper 0.681)", metric: mae_z, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [noise]}
tests:
  - name: "MAE x against LADRC, noisy odometry"
    metric: mae_x
    factor: controller
    baseline: LADRC
    where: {noise: mocap}
  - name: "MAE y against LADRC, noisy odometry"
    metric: mae_y
    factor: controller
    baseline: LADRC
    where: {noise: mocap}
figures:
  - {type: box, name: mae_x_noisy, metric: mae_x, x: controller, where: {noise: mocap}}
  - {type: box, name: pulse_peak_noisy, metric: pulse_peak_max, x: controller, where: {noise: mocap}}
