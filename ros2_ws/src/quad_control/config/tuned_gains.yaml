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
  cost: 0.03483
  cpu_min: 10.2
  evaluations: 240
  gains:
    b0_scale: 0.7906
    omega_c_rp: 15.75
    omega_c_xy: 2.812
    omega_c_yaw: 2.344
    omega_c_z: 4.268
    omega_o_rp: 79.67
    omega_o_xy: 12.65
    omega_o_yaw: 16.87
    omega_o_z: 13.5
  options:
    eso_order: full
lqr:
  budget: 120
  cost: 0.03323
  cpu_min: 10.1
  evaluations: 240
  gains:
    q_att_rp: 7.153
    q_att_yaw: 84.9
    q_int_xy: 1.085
    q_int_z: 27.11
    q_pos_xy: 410.3
    q_pos_z: 10.59
    q_rate_rp: 1.881
    q_vel_xy: 5.646
    q_vel_z: 1.485
    r_torque_rp: 4.768
    r_torque_yaw: 50.0
    rate_cutoff_att_hz: 96.0
    rate_cutoff_pos_hz: 11.72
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
