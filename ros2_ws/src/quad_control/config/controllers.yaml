# Default gains of the quad_control controllers (ROS 2 parameters file).
# Generated from the config dataclasses by quad_control.registry.default_parameters_yaml();
# keys are <controller>.<field>; units after each value. The node uses the
# block of the controller selected by its `controller_type` parameter.
controller:
  ros__parameters:
    pid.max_tilt: 0.6  # rad, largest angle between the thrust vector and world +z
    pid.max_acceleration_xy: 6.0  # m/s^2, horizontal desired-acceleration limit
    pid.max_acceleration_z: 6.0  # m/s^2, vertical desired-acceleration limit (both signs)
    pid.min_thrust_fraction: 0.05  # 1, lowest collective thrust, fraction of max_thrust
    pid.max_thrust_fraction: 0.95  # 1, highest collective thrust, fraction of max_thrust
    pid.max_angular_acceleration_rp: 80.0  # rad/s^2, roll/pitch angular-acceleration limit
    pid.max_angular_acceleration_yaw: 4.0  # rad/s^2, yaw angular-acceleration limit
    pid.feedforward: true  # use the reference's velocity, acceleration and yaw rate; false: the paper's eq. 38 form, the law sees the reference position and yaw only
    pid.kp_xy: 33.16  # 1/s^2, horizontal position proportional gain
    pid.ki_xy: 0.3906  # 1/s^3, horizontal position integral gain
    pid.kd_xy: 11.66  # 1/s, horizontal velocity (derivative) gain
    pid.kp_z: 62.91  # 1/s^2, altitude proportional gain
    pid.ki_z: 80.53  # 1/s^3, altitude integral gain
    pid.kd_z: 18.43  # 1/s, vertical velocity (derivative) gain
    pid.kp_rp: 320.0  # 1/s^2, roll/pitch angle proportional gain
    pid.ki_rp: 50.0  # 1/s^3, roll/pitch angle integral gain
    pid.kd_rp: 38.4  # 1/s, roll/pitch rate (derivative) gain
    pid.kp_yaw: 40.0  # 1/s^2, yaw angle proportional gain
    pid.ki_yaw: 5.0  # 1/s^3, yaw angle integral gain
    pid.kd_yaw: 10.0  # 1/s, yaw rate (derivative) gain
    pid.i_limit_xy: 3.0  # m/s^2, bound of the horizontal integral contribution
    pid.i_limit_z: 4.0  # m/s^2, bound of the vertical integral contribution
    pid.i_limit_rp: 40.0  # rad/s^2, bound of the roll/pitch integral contribution
    pid.i_limit_yaw: 3.0  # rad/s^2, bound of the yaw integral contribution
    pid.d_cutoff_pos_hz: 30.0  # Hz, derivative-term velocity filter cutoff (<= 0: off)
    pid.d_cutoff_att_hz: 96.0  # Hz, derivative-term gyro-rate filter cutoff (<= 0: off)
    lqr.max_tilt: 0.6  # rad, largest angle between the thrust vector and world +z
    lqr.max_acceleration_xy: 6.0  # m/s^2, horizontal desired-acceleration limit
    lqr.max_acceleration_z: 6.0  # m/s^2, vertical desired-acceleration limit (both signs)
    lqr.min_thrust_fraction: 0.05  # 1, lowest collective thrust, fraction of max_thrust
    lqr.max_thrust_fraction: 0.95  # 1, highest collective thrust, fraction of max_thrust
    lqr.max_angular_acceleration_rp: 80.0  # rad/s^2, roll/pitch angular-acceleration limit
    lqr.max_angular_acceleration_yaw: 4.0  # rad/s^2, yaw angular-acceleration limit
    lqr.feedforward: true  # use the reference's velocity, acceleration and yaw rate; false: the paper's eq. 38 form, the law sees the reference position and yaw only
    lqr.q_pos_xy: 410.3  # 1/m^2, weight of horizontal position error
    lqr.q_pos_z: 10.59  # 1/m^2, weight of altitude error
    lqr.q_vel_xy: 5.646  # s^2/m^2, weight of horizontal velocity error
    lqr.q_vel_z: 1.485  # s^2/m^2, weight of vertical velocity error
    lqr.q_att_rp: 7.153  # 1/rad^2, weight of roll/pitch angle
    lqr.q_att_yaw: 84.9  # 1/rad^2, weight of yaw error
    lqr.q_rate_rp: 1.881  # s^2/rad^2, weight of roll/pitch rates
    lqr.q_rate_yaw: 0.05  # s^2/rad^2, weight of yaw rate
    lqr.r_thrust: 0.05  # 1/N^2, weight of collective thrust deviation
    lqr.r_torque_rp: 4.768  # 1/(N*m)^2, weight of roll/pitch torque
    lqr.r_torque_yaw: 50.0  # 1/(N*m)^2, weight of yaw torque
    lqr.integral: true  # append integrators of the x, y, z and yaw errors
    lqr.q_int_xy: 1.085  # 1/(m*s)^2, weight of the horizontal error integral
    lqr.q_int_z: 27.11  # 1/(m*s)^2, weight of the altitude error integral
    lqr.q_int_yaw: 1.0  # 1/(rad*s)^2, weight of the yaw error integral
    lqr.i_limit_xy: 3.0  # m/s^2, bound of the horizontal integral contribution
    lqr.i_limit_z: 4.0  # m/s^2, bound of the vertical integral contribution
    lqr.i_limit_yaw: 3.0  # rad/s^2, bound of the yaw integral contribution
    lqr.rate_cutoff_pos_hz: 11.72  # Hz, measured-velocity low-pass cutoff (<= 0: off)
    lqr.rate_cutoff_att_hz: 96.0  # Hz, measured body-rate low-pass cutoff (<= 0: off)
    ladrc.max_tilt: 0.6  # rad, largest angle between the thrust vector and world +z
    ladrc.max_acceleration_xy: 6.0  # m/s^2, horizontal desired-acceleration limit
    ladrc.max_acceleration_z: 6.0  # m/s^2, vertical desired-acceleration limit (both signs)
    ladrc.min_thrust_fraction: 0.05  # 1, lowest collective thrust, fraction of max_thrust
    ladrc.max_thrust_fraction: 0.95  # 1, highest collective thrust, fraction of max_thrust
    ladrc.max_angular_acceleration_rp: 80.0  # rad/s^2, roll/pitch angular-acceleration limit
    ladrc.max_angular_acceleration_yaw: 4.0  # rad/s^2, yaw angular-acceleration limit
    ladrc.feedforward: true  # use the reference's velocity, acceleration and yaw rate; false: the paper's eq. 38 form, the law sees the reference position and yaw only
    ladrc.omega_c_xy: 3.162  # rad/s, horizontal controller bandwidth (kp = w^2, kd = 2 w)
    ladrc.omega_c_z: 5.725  # rad/s, altitude controller bandwidth
    ladrc.omega_c_rp: 16.7  # rad/s, roll/pitch controller bandwidth
    ladrc.omega_c_yaw: 6.0  # rad/s, yaw controller bandwidth
    ladrc.omega_o_xy: 10.0  # rad/s, horizontal observer bandwidth (every observer pole at -w_o)
    ladrc.omega_o_z: 19.2  # rad/s, altitude observer bandwidth
    ladrc.omega_o_rp: 56.0  # rad/s, roll/pitch observer bandwidth
    ladrc.omega_o_yaw: 18.97  # rad/s, yaw observer bandwidth
    ladrc.b0_scale: 0.5893  # 1, input gain b0 relative to the nominal model (1 = nominal)
    ladrc.eso_actuator_lag: true  # pass the observer input through the nominal motor lag
    ladrc.eso_position_input: "thrust"  # position observers' input: setpoint, thrust
    ladrc.eso_discretisation: "zoh_current"  # one of zoh_current, zoh, euler
    ladrc.eso_order: "reduced"  # reduced: a second-order observer of (y', f) from the measured rate (eqs. 36-37); full: the third-order LESO on the output (eqs. 34-35)
    ladrc.td_enabled: false  # shape references with the tracking differentiator (eqs. 32-33)
    ladrc.td_r_pos: 20.0  # m/s^2, TD speed factor r0 of the position channels
    ladrc.td_r_att: 400.0  # rad/s^2, TD speed factor r0 of the attitude channels
    ladrc.td_h0_steps: 2.0  # 1, TD filter factor h0 in control periods
    ladrc.nlsef_enabled: false  # fal-based nonlinear error feedback (eqs. 29-30)
    ladrc.nlsef_alpha: 0.5  # 1, fal exponent a (paper: 0.5)
    ladrc.nlsef_delta_pos: 0.2  # m, fal linear-zone half width, position channels
    ladrc.nlsef_delta_att: 0.1  # rad, fal linear-zone half width, attitude channels
