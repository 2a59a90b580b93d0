# Straight docking move that ends a merge: the part first aligns to a standoff pose
# (the target shifted back by standoff_distance along -axis), then creeps along +axis to the target.
# standoff_distance = 0 means a single-phase move.

float64 standoff_distance   # m, >= 0
geometry_msgs/Vector3 axis  # docking direction in the world frame (normalised by the planner; non-zero if standoff_distance > 0)
float64 creep_speed         # m/s of the part along axis during the docking move, > 0 if standoff_distance > 0
