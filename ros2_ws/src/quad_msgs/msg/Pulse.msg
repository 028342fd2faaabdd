# A rectangular pulse disturbance applied by the plant.

float64 start                   # s, simulated start time; negative means "now"
float64 duration                # s
geometry_msgs/Vector3 force     # N, in the world frame (ENU)
geometry_msgs/Vector3 torque    # N*m, in the body frame (FLU)
