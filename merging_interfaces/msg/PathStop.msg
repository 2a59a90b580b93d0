# A coordinated, path-consistent stop: every driver slows its own trajectory clock tau with the same ramp of the
# clock rate kappa = dtau/dt from 1 to 0, starting at header.stamp, so all 12 axes stay on the planned rigid-body
# path and stand still at one point of it. The ramp keeps every axis within its e-stop limits a_stop and j_stop:
# it is the clock on which a virtual axis, trajectory p(u) = u + c u^2/2 of the clock's advance u (speed 1 at the
# ramp start, accelerated by the trajectory itself at c = trajectory_acceleration), makes its shortest stop within
# |p''| <= path_deceleration and |p'''| <= path_jerk (merging_core.path_stop.StopRamp). Designed on the axis whose
# own stop is the longest (c = its q''/q', the limits its own over its speed), that axis stops as fast as it can.
# A request (path_deceleration = 0, e.g. an operator's cancel) asks the drivers to design the ramp and publish it.

std_msgs/Header header      # stamp = start of the ramp, on the drivers' common clock
string origin               # node that requested the stop
string reason               # what was detected, with the value and the limit
float64 stop_duration       # s from the ramp start to standstill (0 for a request)
float64 path_deceleration   # 1/s, the virtual axis' deceleration limit (peak |d kappa / dt| when c = 0)
float64 path_jerk           # 1/s^2, the virtual axis' jerk limit (peak |d^2 kappa / dt^2| when c = 0)
float64 trajectory_acceleration  # 1/s, c (0: kappa_ddot -path_jerk, 0, +path_jerk)
