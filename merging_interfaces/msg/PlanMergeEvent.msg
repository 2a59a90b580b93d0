# One /plan_merge call as recorded: the request and the answer (rosbag2 service events are not readable
# by independent readers, so the planner republishes each call as this message).

std_msgs/Header header   # stamp = time the answer was sent
MergeRequest request
MergePlan plan
float64 planning_time    # s of wall time spent planning
