# A driver's command to its positioner's drives, sent every loop step (merging_core.movement_authority): the
# movement authority over its trajectory. The drives run the trajectory's clock at rate 1 until ramp_start, then
# slow it along the path to standstill with the ramp (PathStop's, kappa from 1 to 0): the end of the authority,
# which the driver moves later while all is well, or a coordinated stop. Drives that hear no more commands finish
# the last authority and stand still on the path; peer drivers watch these commands as the driver's heartbeat.

std_msgs/Header header                       # stamp = when sent, on the common clock
uint64 sequence                              # counts up by one per message from 0
builtin_interfaces/Time trajectory_start     # the trajectory this authority is for (its start on the common clock)
builtin_interfaces/Time ramp_start           # s of the common clock at which the ramp begins
float64 path_deceleration                    # 1/s, the ramp's deceleration limit (PathStop)
float64 path_jerk                            # 1/s^2, the ramp's jerk limit (PathStop)
float64 trajectory_acceleration              # 1/s, the ramp's trajectory acceleration (PathStop; 0 for an authority)
bool stopping                                # true: a coordinated stop (origin, reason); false: the authority's end
string origin                                # for a stop: the node that decided it
string reason                                # for a stop: what was detected, with the value and the limit
