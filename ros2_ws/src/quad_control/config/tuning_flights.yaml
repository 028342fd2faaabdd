# The TRAINING set of the controller tuning (`python bench/bench_tracking.py --tune`): the gain
# search flies these flights and nothing else. Read by quad_control.tuning.load_training_set().
# The gain defaults shipped (config dataclasses, config/controllers.yaml, ladrc.FULL_ORDER_ESO)
# are this search's result, recorded in config/tuned_gains.yaml (test/test_tuned_defaults.py
# checks the defaults equal it). Besides the flights' cost, the search keeps every candidate
# within what the control rate and the cascade realise (quad_control.tuning.sampling_violations)
# and treats failed step, pulse and settling checks as constraints (quad_control README "Tuning").
#
# Never in it: the benchmark (the paper spiral, R 5 m, 3 turns, 3 -> 10 m, 40 s, with the four
# pulses of quad_bringup's scenarios/tracking/paper_spiral.yaml, mass x1.1 / inertia x1.15) and
# the grid of the tracking_robustness campaign (that spiral at 40 / 25 / 21 s, plants 1.0/1.0,
# 1.1/1.15, 1.2/1.25 with motor lag x1 or x1.5, the scenario's pulses x0.5 / x1 / x1.5). A test
# (quad_campaign/test/test_tuning_set.py) checks that no training flight shares its reference,
# its plant or a pulse with any of those flights.
#
# Each flight is a `track` trial of quad_campaign (parameters as in quad_campaign.trials: the
# scenario only supplies the vehicle file and the 250 Hz control rate; every field the
# benchmark sets is overridden) and a seed (odometry noise; the benchmark and campaigns use
# seeds 0-9). role `track`: its summed per-axis MAE of the true position is the tuning cost, and
# each of its pulses must be back in its band within its window; role `step`: a 1 m step from
# hover, penalised if it crashes, tilts beyond the cascade's limit, leaves `settle` m at any time
# in its last second or swings a command over a quarter of its range there (stage 1 of the
# search checks the first step only, stage 2 all of them).
#
# Together they span speeds of 0 (hover) to about 4.3 m/s, path curvatures of 1/8 to about
# 1/1.5 1/m, plants 10 % lighter to 25 % heavier than the model with motors up to 1.4x slower,
# a one-step odometry latency, mocap and GPS/IMU-level noise, and pulses of 0.15-0.5 s on every
# axis, torques and forces, of other sizes and at other times than the benchmark's.

settle: 0.02            # m, error norm a step must be within at its end

flights:
  - name: slow_tight_spiral          # ~1.8 m/s, curvature 1/3 1/m, light plant
    role: track
    seed: 101
    params:
      reference: spiral
      spiral: {radius: 3.0, turns: 2.0, z_start: 2.0, z_end: 5.0, duration: 24.0, ramp_time: 3.0}
      vehicle: {mass_scale: 0.9, inertia_scale: 0.85, motor_time_constant_scale: 1.0}
      noise: mocap
      pulses:
        - {start: 6.0, duration: 0.25, torque: [0.7, 0.0, 0.0]}
        - {start: 12.0, duration: 0.15, torque: [0.0, 0.0, -0.15]}
        - {start: 18.0, duration: 0.4, force: [3.0, 0.0, 0.0]}

  - name: fast_wide_spiral           # ~4.3 m/s peak, 2.3 m/s^2 centripetal, slow motors
    role: track
    seed: 102
    params:
      reference: spiral
      spiral: {radius: 8.0, turns: 1.0, z_start: 4.0, z_end: 7.0, duration: 15.0, ramp_time: 3.0}
      vehicle: {mass_scale: 1.05, inertia_scale: 1.1, motor_time_constant_scale: 1.25}
      noise: mocap
      pulses:
        - {start: 5.0, duration: 0.2, torque: [0.0, 1.1, 0.0]}
        - {start: 10.0, duration: 0.3, torque: [-0.6, -0.6, 0.0]}

  - name: figure_eight               # lemniscate 12 m x 6 m at up to 3 m/s, odometry one step late
    role: track
    seed: 103
    params:
      reference: path
      path:
        max_speed: 3.0
        max_acceleration: 3.0
        settle: 2.0
        waypoints: [[0.0, 0.0, 4.0], [1.553, 1.5, 4.129], [3.0, 2.598, 4.25], [4.243, 3.0, 4.354],
                    [5.196, 2.598, 4.433], [5.796, 1.5, 4.483], [6.0, 0.0, 4.5], [5.796, -1.5, 4.483],
                    [5.196, -2.598, 4.433], [4.243, -3.0, 4.354], [3.0, -2.598, 4.25], [1.553, -1.5, 4.129],
                    [0.0, 0.0, 4.0], [-1.553, 1.5, 3.871], [-3.0, 2.598, 3.75], [-4.243, 3.0, 3.646],
                    [-5.196, 2.598, 3.567], [-5.796, 1.5, 3.517], [-6.0, 0.0, 3.5], [-5.796, -1.5, 3.517],
                    [-5.196, -2.598, 3.567], [-4.243, -3.0, 3.646], [-3.0, -2.598, 3.75],
                    [-1.553, -1.5, 3.871], [0.0, 0.0, 4.0]]
      vehicle: {mass_scale: 1.15, inertia_scale: 1.2, motor_time_constant_scale: 1.1}
      noise: mocap
      latency_steps: 1
      pulses:
        - {start: 4.0, duration: 0.3, torque: [0.0, 0.0, 0.18]}
        - {start: 10.0, duration: 0.2, torque: [-1.0, 0.0, 0.0]}

  - name: hover_gusts                # hover, GPS/IMU-level noise, slowest motors, torque and force
    role: track
    seed: 104
    params:
      reference: hover
      hover: {position: [0.0, 0.0, 3.0]}
      duration: 8.0
      vehicle: {mass_scale: 0.95, inertia_scale: 1.05, motor_time_constant_scale: 1.4}
      noise: gps_imu
      pulses:
        - {start: 2.0, duration: 0.3, torque: [0.8, -0.8, 0.0]}
        - {start: 5.0, duration: 0.5, force: [0.0, -4.0, 0.0]}

  # 1 m steps from hover to (0, 0, 3), exact odometry: a horizontal one on a light plant, then
  # climbs and a descent on a plant heavier than any the benchmark or the campaigns fly, where a
  # fast attitude loop rides its torque limit and thrust saturates while the vehicle tilts.
  - name: step_horizontal_light
    role: step
    seed: 0
    params: &step
      reference: step
      step: {initial: [0.8, -0.6, 3.0], final: [0.0, 0.0, 3.0], time: 0.0}
      duration: 5.0
      pulses: none
      vehicle: {mass_scale: 0.95, inertia_scale: 0.9, motor_time_constant_scale: 1.0}
  - name: step_climb_heavy_a
    role: step
    seed: 0
    params:
      <<: *step
      step: {initial: [-0.85, 0.0, 2.47321731], final: [0.0, 0.0, 3.0], time: 0.0}
      vehicle: {mass_scale: 1.25, inertia_scale: 1.3, motor_time_constant_scale: 1.0}
  - name: step_climb_heavy_b
    role: step
    seed: 0
    params:
      <<: *step
      step: {initial: [0.6, -0.6, 2.47084974], final: [0.0, 0.0, 3.0], time: 0.0}
      vehicle: {mass_scale: 1.25, inertia_scale: 1.3, motor_time_constant_scale: 1.0}
  - name: step_descent_heavy
    role: step
    seed: 0
    params:
      <<: *step
      step: {initial: [0.0, 0.6, 3.8], final: [0.0, 0.0, 3.0], time: 0.0}
      vehicle: {mass_scale: 1.25, inertia_scale: 1.3, motor_time_constant_scale: 1.0}
