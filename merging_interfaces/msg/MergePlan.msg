# The answer to a merge request: the verified plan, or why there is none.

int32 SUCCESS=0
int32 INVALID_POSE=1          # NaN/inf, zero or non-unit quaternion
int32 OUT_OF_STROKE=2         # some axis would leave its stroke
int32 INFEASIBLE_LIMITS=3     # no motion can meet the velocity/acceleration/jerk/force limits
int32 INVALID_DURATION=4      # negative, NaN, or shorter than the limits allow
int32 UNKNOWN_PROFILE=5
int32 INVALID_DOCKING=6       # negative standoff, zero axis, non-positive creep speed
int32 VERIFICATION_FAILED=7   # the sampled plan broke a limit or the rigid-body constraint
int32 NO_MEASURED_POSE=8      # use_measured_pose requested but no /part/pose received
int32 BUSY=9                  # execution requested while another merge is running
int32 DRIVERS_UNAVAILABLE=10  # execution requested but some positioner driver is not connected
int32 INTERNAL_ERROR=99

bool success
int32 error_code
string message                                 # human-readable; names the value and the limit on failure
trajectory_msgs/JointTrajectory[] trajectories # one per positioner, joints positioner_<i>_x|y|z, axis coordinates in m
builtin_interfaces/Time start_time             # common start of all trajectories (zero when not executed)
builtin_interfaces/Duration duration           # total planned motion time
float64 alignment_duration                     # s of the alignment phase
float64 docking_duration                       # s of the docking phase (0 for single-phase moves)
geometry_msgs/Pose standoff_pose               # end of the alignment phase (= target for single-phase moves)
AxisPeak[] axis_peaks                          # predicted per-axis peaks vs limits, 12 entries
