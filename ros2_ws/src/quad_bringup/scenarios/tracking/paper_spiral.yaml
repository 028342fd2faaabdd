# Paper Section 5.3 / Table 4 tracking scenario: the 3-D spiral with four pulse torques, flown
# by a vehicle whose true mass and inertia differ from the nominal model the controllers use.
# Read by quad_control.scenario.load_scenario() (bench/bench_tracking.py, tests, orchestrator),
# found as quad_bringup.paths.tracking_scenario('paper_spiral').
#
# Keys (SI units throughout):
#   vehicle:          quad_sim vehicle. Optional `file`: vehicle YAML (relative to this file;
#                     default: quad_sim's config/vehicle_default.yaml). Every other key is a
#                     quad_sim.vehicle.VehicleParams field overriding the file, e.g. the model
#                     uncertainty the controllers do not know: true mass = mass * mass_scale,
#                     true inertia = inertia * inertia_scale.
#   spiral:           quad_control.references.SpiralConfig fields: radius m, turns, z_start m,
#                     z_end m, duration s (including both speed ramps), ramp_time s, center
#                     [x, y] m, yaw rad. The vehicle starts hovering on the first point
#                     (center + [radius, 0], z_start) and the reference starts and ends at rest.
#   control_rate_hz:  Hz, controller update rate (the plant holds each command one period).
#   disturbances:     quad_sim.disturbance schedule format:
#                       pulses: [{start s, duration s, torque [x, y, z] N*m body FLU,
#                                 force [x, y, z] N world ENU (optional)}]
#                     The roll/pitch pulses use about 40 % of the default vehicle's roll/pitch
#                     torque authority at hover (~2.3 N*m) on each axis (55 % for the combined
#                     one: at 0.65 N*m per axis the default LADRC's error peaked at 7 mm, under
#                     twice its error before the pulse + 5 mm), the yaw pulse about 87 % of its yaw
#                     authority (~0.23 N*m): strong enough to upset well-tuned controllers,
#                     small enough that the rotors can still fight them. The yaw pulse is above
#                     the cascade's yaw-acceleration limit (4 rad/s^2 x J_z = 0.13 N*m nominal):
#                     at 0.12 N*m the default LADRC compensated it almost at once (heading moved
#                     by 0.004 rad; PID 0.056, LQR 0.149), so the pulse did not upset it visibly.
#   odometry:         the plant's odometry (quad_sim.odometry): noise (none | mocap | gps_imu, or
#                     {position m, velocity m/s, attitude rad, angular_velocity rad/s} per-sample
#                     sigmas), latency_steps (whole control steps; the odometry keeps the current
#                     step's stamp), seed. The paper's setting: ideal sensors.
vehicle:
  mass_scale: 1.1
  inertia_scale: 1.15
spiral:
  radius: 5.0
  turns: 3.0
  z_start: 3.0
  z_end: 10.0
  duration: 40.0
  ramp_time: 4.0
control_rate_hz: 250.0
disturbances:
  pulses:
    - {start: 8.0,  duration: 0.3, torque: [0.9, 0.0, 0.0]}     # roll
    - {start: 16.0, duration: 0.3, torque: [0.0, -0.9, 0.0]}    # pitch
    - {start: 24.0, duration: 0.5, torque: [0.0, 0.0, 0.2]}     # yaw
    - {start: 32.0, duration: 0.3, torque: [-0.9, 0.9, 0.0]}    # roll + pitch
odometry:
  noise: none
  latency_steps: 0
  seed: 0
