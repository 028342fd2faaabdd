description: Does LADRC still win? Five controllers x spiral 40/25/21 s x odometry noise x motor lag mismatch x mass/inertia x pulse size x 10 seeds.
differs_from_paper: >-
  Beyond the paper, which flies one 40 s spiral with ideal sensors. Spiral durations 40 s (the
  paper's), 25 s and 21 s: 21 s is the fastest the vehicle still follows on the nominal plant
  (with exact odometry and motors as modelled PID, LQR and LADRC within about 2 cm there, the
  full-order LESO not; at 20 s the needed 6.9 m/s^2 centripetal
  acceleration exceeds the cascade's 6 m/s^2 limit and all three drift off the spiral by about
  4 m, at 19 s PID crashes). Pulse times scale with the duration (the scenario's 8/16/24/32 s
  of 40 s) and each pulse start is jittered by up to +-1 s per seed, so every seed meets the
  pulses at other points of the spiral. Noise levels: none, mocap (rotorpy's motion-capture
  densities: 5.6 mm, 5.6 cm/s, 0.32 deg, 0.0056 rad/s per sample at 250 Hz) and gps_imu
  (an RTK-GNSS + MEMS-IMU estimate: 2 cm, 5 cm/s, 0.5 deg, 0.005 rad/s), white per sample
  (quad_sim.odometry.OdometryNoise.level has the sources; the plant-side odometry model the plant node
  publishes with). The gains are quad_control's defaults (PID, LQR and both LADRC observers from one constrained tuning
  protocol on the training set, quad_control README "Tuning"); the written-down training set quad_control/config/tuning_flights.yaml holds none of these
  flights (a test checks it). In-pulse metrics (pulse_mae_*, pulse_peak_max,
  pulse_recovery_max): windows from each pulse's start to its end + 2 s, cut at the next pulse; recovered = back
  within 2x the 95th percentile of the error norm over the second before (at least 1 mm). Motor lag: the plant's time constant x1
  or x1.5 of the 30 ms the controllers model. Plants (true mass / inertia vs the nominal
  model): nominal 1.0 / 1.0, the paper scenario's 1.1 / 1.15, heavy 1.2 / 1.25. At 21 s the
  vehicle has no margin left (any of pulse x1.5, a heavier plant or slower motors throws every
  controller off the spiral), so the per-factor tables and plots other than the duration's
  cover the 40 s and 25 s spirals.
kind: track
settings:
  scenario: paper_spiral
  pulse_jitter: 1.0
factors:
  controller:
    cases:
      PID: {controller: pid}
      LQR: {controller: lqr}
      LADRC: {controller: ladrc}
      LADRC full LESO: {controller: ladrc, gains_preset: full_order_eso}
      LADRC no-lag: {controller: ladrc, gains: {eso_actuator_lag: false}}
  spiral.duration: [40.0, 25.0, 21.0]
  noise: [none, mocap, gps_imu]
  vehicle.motor_time_constant_scale: [1.0, 1.5]
  plant:
    zip:
      vehicle.mass_scale: [1.0, 1.1, 1.2]
      vehicle.inertia_scale: [1.0, 1.15, 1.25]
    labels: [nominal, paper, heavy]
  pulse_scale: [0.5, 1.0, 1.5]
seeds: {count: 10, base: 0}
metrics: [mae_x, mae_y, mae_z, pulse_mae_x, pulse_mae_y, rmse_x, itae_x, pulse_peak_max, pulse_recovery_max, crashed]
tables:
  - {name: "By spiral duration (s)", rows: [controller], cols: [spiral.duration],
     metrics: [mae_x, mae_y, mae_z, pulse_mae_x, pulse_mae_y, rmse_x, itae_x, pulse_peak_max, pulse_recovery_max, crashed]}
  - {name: "By odometry noise, 40 and 25 s spirals (21 s: see the duration table)", where: {spiral.duration: [40.0, 25.0]}, rows: [controller], cols: [noise],
     metrics: [mae_x, mae_y, mae_z, pulse_mae_x, pulse_mae_y, rmse_x, itae_x, pulse_peak_max, pulse_recovery_max, crashed]}
  - {name: "By motor time-constant mismatch (plant / model), 40 and 25 s spirals (21 s: see the duration table)", where: {spiral.duration: [40.0, 25.0]}, rows: [controller],
     cols: [vehicle.motor_time_constant_scale],
     metrics: [mae_x, mae_y, mae_z, pulse_mae_x, pulse_mae_y, rmse_x, itae_x, pulse_peak_max, pulse_recovery_max, crashed]}
  - {name: "By plant mass / inertia, 40 and 25 s spirals (21 s: see the duration table)", where: {spiral.duration: [40.0, 25.0]}, rows: [controller], cols: [plant],
     metrics: [mae_x, mae_y, mae_z, pulse_mae_x, pulse_mae_y, rmse_x, itae_x, pulse_peak_max, pulse_recovery_max, crashed]}
  - {name: "By pulse magnitude (x the scenario's), 40 and 25 s spirals (21 s: see the duration table)", where: {spiral.duration: [40.0, 25.0]}, rows: [controller], cols: [pulse_scale],
     metrics: [mae_x, mae_y, mae_z, pulse_mae_x, pulse_mae_y, rmse_x, itae_x, pulse_peak_max, pulse_recovery_max, crashed]}
ratios:
  - {name: "LADRC / PID MAE x, 40 and 25 s spirals", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [noise], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "LADRC / LQR MAE x, 40 and 25 s spirals", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [noise], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "LADRC / PID MAE x", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [spiral.duration]}
  - {name: "LADRC / PID peak pulse error, 40 and 25 s spirals", metric: pulse_peak_max, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [pulse_scale], where: {spiral.duration: [40.0, 25.0]}}
tests:
  - {name: "MAE x against LADRC, per spiral duration", metric: mae_x, factor: controller, baseline: LADRC, by: [spiral.duration]}
  - {name: "MAE x against LADRC, per noise level, 40 and 25 s spirals", metric: mae_x, factor: controller, baseline: LADRC, by: [noise], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE x against LADRC, per motor mismatch, 40 and 25 s spirals", metric: mae_x, factor: controller, baseline: LADRC, by: [vehicle.motor_time_constant_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE x against LADRC, per plant, 40 and 25 s spirals", metric: mae_x, factor: controller, baseline: LADRC, by: [plant], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE x against LADRC, per pulse magnitude, 40 and 25 s spirals", metric: mae_x, factor: controller, baseline: LADRC, by: [pulse_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE y against LADRC, per spiral duration", metric: mae_y, factor: controller, baseline: LADRC, by: [spiral.duration]}
  - {name: "MAE y against LADRC, per noise level, 40 and 25 s spirals", metric: mae_y, factor: controller, baseline: LADRC, by: [noise], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE y against LADRC, per motor mismatch, 40 and 25 s spirals", metric: mae_y, factor: controller, baseline: LADRC, by: [vehicle.motor_time_constant_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE y against LADRC, per plant, 40 and 25 s spirals", metric: mae_y, factor: controller, baseline: LADRC, by: [plant], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE y against LADRC, per pulse magnitude, 40 and 25 s spirals", metric: mae_y, factor: controller, baseline: LADRC, by: [pulse_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE z against LADRC, per spiral duration", metric: mae_z, factor: controller, baseline: LADRC, by: [spiral.duration]}
  - {name: "MAE z against LADRC, per noise level, 40 and 25 s spirals", metric: mae_z, factor: controller, baseline: LADRC, by: [noise], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE z against LADRC, per motor mismatch, 40 and 25 s spirals", metric: mae_z, factor: controller, baseline: LADRC, by: [vehicle.motor_time_constant_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE z against LADRC, per plant, 40 and 25 s spirals", metric: mae_z, factor: controller, baseline: LADRC, by: [plant], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "MAE z against LADRC, per pulse magnitude, 40 and 25 s spirals", metric: mae_z, factor: controller, baseline: LADRC, by: [pulse_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "In-pulse MAE x against LADRC, per spiral duration", metric: pulse_mae_x, factor: controller, baseline: LADRC, by: [spiral.duration]}
  - {name: "In-pulse MAE x against LADRC, per noise level, 40 and 25 s spirals", metric: pulse_mae_x, factor: controller, baseline: LADRC, by: [noise], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "In-pulse MAE x against LADRC, per motor mismatch, 40 and 25 s spirals", metric: pulse_mae_x, factor: controller, baseline: LADRC, by: [vehicle.motor_time_constant_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "In-pulse MAE x against LADRC, per plant, 40 and 25 s spirals", metric: pulse_mae_x, factor: controller, baseline: LADRC, by: [plant], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "In-pulse MAE x against LADRC, per pulse magnitude, 40 and 25 s spirals", metric: pulse_mae_x, factor: controller, baseline: LADRC, by: [pulse_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "Peak pulse deviation against LADRC, per spiral duration", metric: pulse_peak_max, factor: controller, baseline: LADRC, by: [spiral.duration]}
  - {name: "Peak pulse deviation against LADRC, per noise level, 40 and 25 s spirals", metric: pulse_peak_max, factor: controller, baseline: LADRC, by: [noise], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "Peak pulse deviation against LADRC, per motor mismatch, 40 and 25 s spirals", metric: pulse_peak_max, factor: controller, baseline: LADRC, by: [vehicle.motor_time_constant_scale], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "Peak pulse deviation against LADRC, per plant, 40 and 25 s spirals", metric: pulse_peak_max, factor: controller, baseline: LADRC, by: [plant], where: {spiral.duration: [40.0, 25.0]}}
  - {name: "Peak pulse deviation against LADRC, per pulse magnitude, 40 and 25 s spirals", metric: pulse_peak_max, factor: controller, baseline: LADRC, by: [pulse_scale], where: {spiral.duration: [40.0, 25.0]}}
figures:
  - {type: factor, name: mae_x, metric: mae_x, group: controller, where: {spiral.duration: [40.0, 25.0]}}
  - {type: factor, name: pulse_peak, metric: pulse_peak_max, group: controller, where: {spiral.duration: [40.0, 25.0]}}
  - {type: factor, name: itae_x, metric: itae_x, group: controller, where: {spiral.duration: [40.0, 25.0]}}
  - {type: factor, name: pulse_mae_x, metric: pulse_mae_x, group: controller, where: {spiral.duration: [40.0, 25.0]}}
  - {type: box, name: mae_x_by_duration, metric: mae_x, x: controller, by: [spiral.duration]}
