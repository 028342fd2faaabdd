# Plant status, published every status period of simulated time.

std_msgs/Header header          # stamp: simulated time
uint64 step                     # control steps completed since the last reset
float64 sim_time                # s, simulated time
bool lockstep                   # true: the plant waits for one command per step
bool waiting_for_command        # true while the plant waits on the command for `step`
bool started                    # false until the `start` service is called (autostart false)
bool finished                   # reached stop_time: no further steps until reset
bool crashed                    # latched until reset
string crash_reason             # empty unless crashed
uint64 rejected_commands        # commands rejected since start: unreadable bytes, non-finite values,
                                # a step or stamp that is not the pending one's (ahead, or inconsistent)
uint64 stale_commands           # answers to a step already taken (a second answer to re-sent odometry,
                                # or to odometry from before the last reset): ignored, harmless
uint64 saturated_commands       # commands limited by the rotor speed bounds since start
uint32 odom_subscribers         # subscriptions matched to odom (the controller, a recorder, ...)
uint32 cmd_publishers           # publishers matched to cmd
float64 real_time_factor        # simulated seconds per wall second over the last status period
