# Results of `python bench/bench_tracking.py --tune --tuned-file <this file>` (one entry per
# controller variant). The config defaults equal these gains (test/test_tuned_defaults.py).
ladrc:
  budget: 120
  cost: 0.01631
  cpu_min: 7.5
  evaluations: 177
  gains:
    b0_scale: 0.5893
    omega_c_rp: 16.7
    omega_c_xy: 3.162
    omega_c_yaw: 6.0
    omega_c_z: 5.725
    omega_o_rp: 56.0
    omega_o_xy: 10.0
    omega_o_yaw: 18.97
    omega_o_z: 19.2
  options: {}
ladrc_full:
  budget: 120
  cost: 0.03077
  cpu_min: 6.8
  evaluations: 223
  gains:
    b0_scale: 0.7906
    omega_c_rp: 14.0
    omega_c_xy: 4.0
    omega_c_yaw: 1.465
    omega_c_z: 4.8
    omega_o_rp: 70.84
    omega_o_xy: 14.23
    omega_o_yaw: 26.99
    omega_o_z: 15.18
  options:
    eso_order: full
lqr:
  budget: 120
  cost: 0.2215
  cpu_min: 9.6
  evaluations: 240
  gains:
    q_att_rp: 0.3815
    q_att_yaw: 4.0
    q_int_xy: 16.38
    q_int_z: 65.54
    q_pos_xy: 51.2
    q_pos_z: 25.0
    q_rate_rp: 0.2048
    q_vel_xy: 0.149
    q_vel_z: 6.4
    r_torque_rp: 1.164
    r_torque_yaw: 50.0
    rate_cutoff_att_hz: 96.0
    rate_cutoff_pos_hz: 18.75
  not_adopted: 'fails test_tracking_bounds.py''s spiral bound and 4 s pulse recovery
    (lqr, feed-forward); the search ended with penalties left (one unrecovered training
    pulse, 0.608 rad tilt in the heavy descent, 2.07 cm in the light step''s last
    second): LQR keeps the earlier two-flight protocol''s gains (quad_control README,
    Tuning)'
  options: {}
pid:
  budget: 120
  cost: 0.01682
  cpu_min: 9.0
  evaluations: 240
  gains:
    d_cutoff_att_hz: 96.0
    d_cutoff_pos_hz: 30.0
    kd_rp: 38.4
    kd_xy: 11.66
    kd_yaw: 10.0
    kd_z: 18.43
    ki_rp: 50.0
    ki_xy: 0.3906
    ki_z: 80.53
    kp_rp: 320.0
    kp_xy: 33.16
    kp_yaw: 40.0
    kp_z: 62.91
  options: {}
