description: a 4 s quarter spiral with one roll pulse, for tests and quick checks
controller: ladrc
tracking:
  vehicle: {mass_scale: 1.1, inertia_scale: 1.15}
  spiral: {radius: 2.0, turns: 0.25, z_start: 2.0, z_end: 2.5, duration: 4.0, ramp_time: 1.0}
  control_rate_hz: 250.0
  disturbances:
    pulses:
      - {start: 2.0, duration: 0.2, torque: [0.4, 0.0, 0.0]}
