# Field-compatible with control_msgs/JointTrajectoryControllerState (Jazzy), single-DOF joints only.

std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint reference  # the setpoint sent to the backend
trajectory_msgs/JointTrajectoryPoint feedback   # the measured state
trajectory_msgs/JointTrajectoryPoint error      # reference - feedback
trajectory_msgs/JointTrajectoryPoint output     # the command written to the backend
float64 speed_scaling_factor                    # 1 while following, falls to 0 during a path-consistent stop
