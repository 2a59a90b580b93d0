"""QoS and topic names shared by the system's nodes."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Streams published at the loop rate and recorded: reliable, and a history deep enough (5 s at 100 Hz) that a
# recorder that falls behind for a moment loses nothing; volatile, so that late joiners get no stale states.
STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=500,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# Coordinated path-consistent stops (merging_interfaces/PathStop): any driver or the planner publishes, all obey.
PATH_STOP_TOPIC = "/merging/path_stop"

# The per-positioner trajectories: kept for late joiners (transient local, the newest one), so that a watcher that
# subscribes with TRAJECTORY_WATCH_QOS (peer drivers designing stops, the simulated drives) cannot miss it. A
# driver's own subscription stays volatile: it executes only what is published while it listens.
TRAJECTORY_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
TRAJECTORY_WATCH_QOS = TRAJECTORY_QOS
