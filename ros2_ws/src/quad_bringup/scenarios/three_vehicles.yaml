description: three vehicles plan their own paths on the small map and fly them in one world, departing 4 s apart
controller: ladrc
plan:
  map: small              # ros2_ws/src/quad_planner/config/maps/small.yaml (200 m x 200 m)
  algorithm: hamt_aisl_pso
  seed: 0                 # a vehicle without its own seed plans with seed + its index
path:
  max_speed: 12.0         # m/s
  max_acceleration: 3.0   # m/s^2
  settle_time: 3.0        # s of hover at the goal
vehicle:
  mass_scale: 1.1         # every vehicle's true plant, unless it says otherwise
  inertia_scale: 1.15
control_rate_hz: 250.0
disturbances:
  pulses:
    - {start: 10.0, duration: 0.3, torque: [0.6, 0.0, 0.0]}
vehicles:                 # one world (quad_sim world), one clock, one bag; namespaces /uav1 ...
  - {name: uav1, controller: pid}
  - {name: uav2, controller: lqr, departure: 4.0, start: [20.0, 30.0, 5.0]}
  - name: uav3
    departure: 8.0
    goal: [180.0, 185.0, 12.0]
    vehicle: {mass_scale: 1.3}           # heavier than the others (and than its controller thinks)
    disturbances:                        # its own pulses instead of the scenario's
      pulses:
        - {start: 14.0, duration: 0.3, torque: [0.0, -0.6, 0.0]}
