# Field-compatible with control_msgs/JointTolerance: 0 = use the default, -1 = no check (SI).

string name
float64 position      # m
float64 velocity      # m/s
float64 acceleration  # m/s^2
float64 effort        # N
