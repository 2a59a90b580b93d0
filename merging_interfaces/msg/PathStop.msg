# A coordinated, path-consistent stop: every driver slows its own trajectory clock tau with the same ramp of the
# clock rate kappa = dtau/dt from 1 to 0, starting at header.stamp, so all 12 axes stay on the planned rigid-body
# path and stand still at one point of it. The ramp keeps every axis within its e-stop limits a_stop and j_stop.
# A request (path_deceleration = 0, e.g. an operator's cancel) asks the drivers to design the ramp and publish it.

std_msgs/Header header      # stamp = start of the ramp, on the drivers' common clock
string origin               # node that requested the stop
string reason               # what was detected, with the value and the limit
float64 stop_duration       # s from the ramp start to standstill (0 for a request)
float64 path_deceleration   # 1/s, peak |d kappa / dt| of the ramp
float64 path_jerk           # 1/s^2, peak |d^2 kappa / dt^2| of the ramp
