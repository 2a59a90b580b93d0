# What to merge: from where, to where, how. All SI, world frame (REP 103).

string PROFILE_QUINTIC=quintic            # the paper's rest-to-rest quintic (Du & Zou eq. 19) on the SO(3) geodesic
string PROFILE_TIME_OPTIMAL=time_optimal  # jerk-limited time-optimal shared time scaling

bool use_measured_pose          # true: start from the latest /part/pose; false: start from initial_pose
geometry_msgs/Pose initial_pose # m, unit quaternion
geometry_msgs/Pose target_pose  # m, unit quaternion
string profile                  # PROFILE_*
float64 duration                # s of the alignment phase; 0 = shortest feasible
DockingApproach docking
bool execute                    # true: publish the trajectories to the axis drivers
