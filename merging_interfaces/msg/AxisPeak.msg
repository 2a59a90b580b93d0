# Predicted extreme values of one axis over a plan, with the limits they are checked against (SI).

string joint_name             # positioner_<i>_<x|y|z>
float64 min_position          # m, axis coordinate (0 at the nominal pose)
float64 max_position          # m
float64 stroke_min            # m
float64 stroke_max            # m
float64 peak_velocity         # m/s, max |v|
float64 velocity_limit        # m/s
float64 peak_acceleration     # m/s^2, max |a|
float64 acceleration_limit    # m/s^2
float64 peak_jerk             # m/s^3, max |j|
float64 jerk_limit            # m/s^3
float64 peak_force            # N, max |F| of the axis drive force (min-norm distribution)
float64 force_limit           # N
