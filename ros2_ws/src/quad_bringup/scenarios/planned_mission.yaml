description: plan with HAMT-AISL-PSO on the default 1 km map, then fly the smoothed path
controller: ladrc
plan:
  map: default            # ros2_ws/src/quad_planner/config/maps/default.yaml
  algorithm: hamt_aisl_pso
  seed: 0
path:
  max_speed: 12.0         # m/s
  max_acceleration: 3.0   # m/s^2
  settle_time: 3.0        # s of hover at the goal
vehicle:
  mass_scale: 1.1         # the true vehicle is heavier and ...
  inertia_scale: 1.15     # ... less agile than the controllers' nominal model
control_rate_hz: 250.0
disturbances:
  pulses:
    - {start: 20.0, duration: 0.3, torque: [0.6, 0.0, 0.0]}
    - {start: 40.0, duration: 0.3, torque: [0.0, -0.6, 0.0]}
