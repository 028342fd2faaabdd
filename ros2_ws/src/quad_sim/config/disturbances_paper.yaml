# Paper scenario (Section 4, tracking experiment): four rectangular torque pulses on the attitude
# channels while the vehicle flies the 3D spiral (3 turns, radius 5 m, altitude 3 -> 10 m, 40 s).
# The paper gives neither times nor magnitudes; these are spread over the 40 s flight and sized
# to visibly upset a well-tuned controller without saturating the rotors of the default vehicle
# (roll/pitch authority about 2.3 N*m, yaw about 0.22 N*m at hover).
# Read by quad_sim.disturbance.load_schedule(). Each pulse is active on [start, start + duration).
#   start:    s, simulated time
#   duration: s
#   torque:   N*m about body FLU x (roll), y (pitch), z (yaw)
#   force:    N in world ENU (optional, default zero)
pulses:
  - {start: 8.0,  duration: 0.2, torque: [0.5, 0.0, 0.0],   force: [0.0, 0.0, 0.0]}   # roll
  - {start: 16.0, duration: 0.2, torque: [0.0, 0.5, 0.0],   force: [0.0, 0.0, 0.0]}   # pitch
  - {start: 24.0, duration: 0.2, torque: [0.0, 0.0, 0.1],   force: [0.0, 0.0, 0.0]}   # yaw
  - {start: 32.0, duration: 0.2, torque: [-0.4, -0.4, 0.0], force: [0.0, 0.0, 0.0]}  # roll + pitch
