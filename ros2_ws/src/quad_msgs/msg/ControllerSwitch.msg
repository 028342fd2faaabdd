# A change of the flying control law or of its gains, published by the controller at the step
# it takes effect (latched: the last one reaches late subscribers and recordings).

std_msgs/Header header          # stamp: simulated time of the first step the new law answers
uint64 step                     # that plant step
string from_controller          # pid | lqr | ladrc: the law that answered the step before
string to_controller            # the law answering from this step on (the same for new gains)
string reason                   # parameter (ros2 param set controller_type), schedule
                                # (switch_schedule), gains (a gain of the flying law changed)
string[] changed                # the parameters behind it, e.g. controller_type, ladrc.omega_c_xy
bool bumpless                   # true: initialised from the state and the last command, so the
                                # command did not jump; false: started from rest (no command yet)
