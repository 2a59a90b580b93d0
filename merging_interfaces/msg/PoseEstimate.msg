# The part pose fitted to the laser tracker's newest measurement of each reflector target (merging_metrology):
# weighted least squares, outliers rejected, covariance from the tracker's noise. Published at the estimator's rate
# whether or not a pose could be fitted.
std_msgs/Header header                        # stamp: when fitted; frame_id: world
bool valid                                    # false: too few fresh targets (message names them)
string message
geometry_msgs/PoseWithCovariance pose         # CoM pose in world; covariance x, y, z (m^2), rotations about x, y, z (rad^2)
builtin_interfaces/Time oldest_measurement    # the oldest measurement the fit used
string[] targets                              # the targets used
float64[] residuals                           # m, |measured - fitted| of each used target
string[] rejected                             # outliers (residual beyond the estimator's threshold)
float64 position_sigma                        # m, RMS standard deviation of the position (sqrt(trace/3))
float64 angle_sigma                           # rad, the same for the attitude
