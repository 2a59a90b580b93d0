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
