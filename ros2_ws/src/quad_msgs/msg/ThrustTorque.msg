# Collective thrust and body torques commanded to the plant (the paper's U1..U4, eq. 16).
# Frames follow REP-103: torques are about the body FLU axes of base_link.
# In lockstep the plant applies this command only if `step` equals the step it waits on.

std_msgs/Header header          # stamp: simulated time of the odometry this command answers
uint64 step                     # plant step this command answers (from the odometry it reacted to)
float64 thrust                  # N, collective thrust along body +z (up)
geometry_msgs/Vector3 torque    # N*m, body roll (x), pitch (y), yaw (z) torques
