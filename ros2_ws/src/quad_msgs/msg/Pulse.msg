# A rectangular pulse disturbance applied by the plant on [start, start + duration).

float64 start                   # s, simulated start time; a negative value means "now" (the
                                # current step); a non-negative time already past is refused
float64 duration                # s, > 0
geometry_msgs/Vector3 force     # N, in the world frame (ENU), through the centre of mass
geometry_msgs/Vector3 torque    # N*m, in the body frame (FLU)
