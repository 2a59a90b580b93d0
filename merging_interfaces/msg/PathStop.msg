# A coordinated, path-consistent stop: every driver slows its own trajectory clock with the same
# time scaling, starting at header.stamp, so all 12 axes stay on the planned rigid-body path.

std_msgs/Header header   # stamp = start of the deceleration, common to all drivers
string origin            # node that requested the stop
string reason            # what was detected, with the value and the limit
float64 stop_duration    # s from full speed to standstill of the trajectory clock
