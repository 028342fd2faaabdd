description: Model uncertainty the controllers do not know, one factor at a time on the paper spiral - odometry latency, rotor thrust and drag coefficients, centre-of-mass offset, and the paper's eq. 38 law - x 10 seeds.
differs_from_paper: >-
  Beyond the paper, which assumes an ideal rigid symmetric vehicle and ideal sensors. Each condition changes one
  thing of the paper_table4 flight (quad_bringup's scenarios/tracking/paper_spiral.yaml, mass x1.1 / inertia x1.15,
  mocap-level odometry noise, pulse starts jittered by up to +-1 s per seed): odometry 1 or 3 control steps late
  (4 / 12 ms; the plant-side odometry model the ROS graph flies too), rotor thrust coefficient x0.9 / x1.1 (the
  mixer still inverts the nominal one), rotor reaction-torque coefficient x1.5, the centre of mass 1.5 cm ahead of or
  3 cm below the geometric centre (thrust and drag act there; quad_sim's README derives the terms), or the paper's
  eq. 38 control law without reference feed-forward (same gains). Gains: quad_control's defaults (README "Tuning"), fitted
  on other flights than these.
kind: track
settings:
  scenario: paper_spiral
  noise: mocap
  pulse_jitter: 1.0
factors:
  controller:
    cases:
      PID: {controller: pid}
      LQR: {controller: lqr}
      LADRC: {controller: ladrc}
      LADRC full LESO: {controller: ladrc, gains_preset: full_order_eso}
  condition:
    cases:
      nominal: {}
      latency 1 step: {latency_steps: 1}
      latency 3 steps: {latency_steps: 3}
      thrust x0.9: {vehicle: {thrust_coefficient_scale: 0.9}}
      thrust x1.1: {vehicle: {thrust_coefficient_scale: 1.1}}
      rotor drag x1.5: {vehicle: {drag_coefficient_scale: 1.5}}
      CoM 1.5 cm ahead: {vehicle: {com_offset: [0.015, 0.0, 0.0]}}
      CoM 3 cm below: {vehicle: {com_offset: [0.0, 0.0, -0.03]}}
      paper eq. 38 form: {gains: {feedforward: false}}
seeds: {count: 10, base: 0}
metrics: [mae_x, mae_y, mae_z, pulse_mae_x, pulse_mae_y, pulse_peak_max, pulse_recovery_max, crashed]
tables:
  - {name: "MAE per axis (m), whole flight", rows: [condition], cols: [controller], metrics: [mae_x, mae_y, mae_z]}
  - {name: "In the pulse windows", rows: [condition], cols: [controller],
     metrics: [pulse_mae_x, pulse_mae_y, pulse_peak_max, pulse_recovery_max, pulses_unrecovered, crashed]}
ratios:
  - {name: "LADRC / PID MAE x", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: PID}, by: [condition]}
  - {name: "LADRC / LQR MAE x", metric: mae_x, numerator: {controller: LADRC}, denominator: {controller: LQR}, by: [condition]}
tests:
  - {name: "MAE x against LADRC, per condition", metric: mae_x, factor: controller, baseline: LADRC, by: [condition]}
  - {name: "MAE y against LADRC, per condition", metric: mae_y, factor: controller, baseline: LADRC, by: [condition]}
  - {name: "MAE z against LADRC, per condition", metric: mae_z, factor: controller, baseline: LADRC, by: [condition]}
  - {name: "In-pulse MAE x against LADRC, per condition", metric: pulse_mae_x, factor: controller, baseline: LADRC, by: [condition]}
  - {name: "Peak pulse deviation against LADRC, per condition", metric: pulse_peak_max, factor: controller, baseline: LADRC, by: [condition]}
figures:
  - {type: factor, name: mae_x, metric: mae_x, group: controller}
  - {type: factor, name: pulse_peak, metric: pulse_peak_max, group: controller}
