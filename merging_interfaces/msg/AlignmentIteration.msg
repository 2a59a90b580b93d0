# One move of a measured merge (ExecuteMerge with measured = true), published by the planner when the part has
# settled after it and was measured.
std_msgs/Header header                 # stamp: when measured
uint32 iteration                       # 0: the nominal move; k: the k-th correction
geometry_msgs/Pose target              # the goal's target pose
geometry_msgs/Pose commanded_target    # the pose commanded on the planning model (the target corrected by what was measured)
float64 correction                     # m, |commanded target - pose before the move| (0 for the nominal move)
PoseEstimate measured                  # the part measured after the move
float64 position_error                 # m, measured pose to the target
float64 orientation_error              # rad
bool within_tolerance                  # the error plus the guard band (metrology.guard_band_sigmas) is
