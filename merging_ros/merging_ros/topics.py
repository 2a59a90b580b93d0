"""Topic, service and action names shared by the system's nodes, with their QoS.

Every name is relative: a cell runs in a namespace (`/cell_a/...`) by remapping `__ns` alone, as the ros2/demos
nodes do. Planner, part sim, recorder and clients live in the cell namespace (default `/`); a positioner's driver
lives in `<cell>/<positioner>` and reaches the cell's names through cell_name().
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Streams published at the loop rate and recorded: reliable, and a history deep enough (5 s at 100 Hz) that a
# recorder that falls behind for a moment loses nothing; volatile, so that late joiners get no stale states.
STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=500,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

PLAN_MERGE_SERVICE = "plan_merge"  # merging_interfaces/PlanMerge
# Server and clients of /plan_merge: a deep history on both sides. Every client's response reader receives the
# answers to all clients and keeps only its history's newest: with the default depth of 10, five clients with ten
# requests each lost answers when their executor fell behind (a request then waits for ever).
SERVICE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=200,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
PLAN_EVENTS_TOPIC = "plan_merge/events"  # every request and answer, for recording
EXECUTE_MERGE_ACTION = "execute_merge"  # merging_interfaces/ExecuteMerge
# geometry_msgs/PoseStamped: the part pose in world; in simulation the ground truth, which the measured mode never
# reads for planning (a laser tracker sees it: merging_sim.laser_tracker_node)
PART_POSE_TOPIC = "part/pose"
# The part pose from the laser tracker's targets (merging_metrology.pose_estimator_node): the standard
# geometry_msgs/PoseWithCovarianceStamped while the fit is valid, and merging_interfaces/PoseEstimate always
MEASURED_POSE_TOPIC = "part/measured_pose"
POSE_ESTIMATE_TOPIC = "part/pose_estimate"
# One record per move of a measured merge (merging_interfaces/AlignmentIteration), for recording and the report
ALIGNMENT_ITERATIONS_TOPIC = "merging/alignment_iterations"
BALL_JOINT_FORCES_TOPIC = "part/ball_joint_forces"  # merging_interfaces/BallJointForces
# Each positioner's force on the part as the standard geometry_msgs/WrenchStamped (viewers draw it as an arrow):
# in the frame <positioner>_ball_joint (at the joint centre, axes of the part), no torque (a ball joint has none)
BALL_JOINT_WRENCH_TOPIC = "ball_joint_wrench"
# Coordinated path-consistent stops (merging_interfaces/PathStop): any driver or the planner publishes, all obey.
PATH_STOP_TOPIC = "merging/path_stop"
# Every command an operator panel sends (merging_interfaces/OperatorCommand), kept for a recorder that joins late
OPERATOR_COMMANDS_TOPIC = "operator/commands"
OPERATOR_COMMANDS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# diagnostic_msgs/DiagnosticArray, as monitoring tools read them (/diagnostics in the root namespace)
DIAGNOSTICS_TOPIC = "diagnostics"
# For 3D viewers (merging_bringup.cell_view_node): tf2_msgs/TFMessage and visualization_msgs/MarkerArray
TF_TOPIC = "tf"
TF_STATIC_TOPIC = "tf_static"
CELL_MARKERS_TOPIC = "cell/markers"
# Frames (REP 105 style names): the cell's fixed frame, the part's (at its CoM), and per positioner frame_of()
WORLD_FRAME, PART_FRAME = "world", "part"
# A positioner's topics, under its name (positioner_topic)
JOINT_TRAJECTORY_TOPIC = "joint_trajectory"  # trajectory_msgs/JointTrajectory, the public interface
JOINT_STATES_TOPIC = "joint_states"
CONTROLLER_STATE_TOPIC = "controller_state"
DRIVER_STATUS_TOPIC = "driver_status"
# Between a driver and its positioner's drives (the simulated cell's, or a fieldbus bridge's): the trajectory the
# driver accepted, its movement authority (merging_interfaces/DriveCommand, also the peers' heartbeat) and what
# the drives report (merging_interfaces/JointTrajectoryControllerState: demand, actual, effort = axis force N)
DRIVE_TRAJECTORY_TOPIC = "drive/trajectory"
DRIVE_COMMAND_TOPIC = "drive/command"
DRIVE_STATE_TOPIC = "drive/state"


def tracker_topic(target: str) -> str:
    """A reflector target's measurements (geometry_msgs/PointStamped, world), e.g. 'laser_tracker/t1'."""
    return f"laser_tracker/{target}"


def frame_of(positioner: str, what: str) -> str:
    """<positioner>_tip (its axes' tip, child of world) or <positioner>_ball_joint (the joint centre, child of part)."""
    return f"{positioner}_{what}"


def positioner_topic(positioner: str, topic: str) -> str:
    """A positioner's topic relative to the cell namespace, e.g. 'positioner_1/joint_trajectory'."""
    return f"{positioner}/{topic}"


def cell_name(node_namespace: str, name: str) -> str:
    """For a node in a positioner's namespace '<cell>/<positioner>': the cell's name, fully qualified."""
    return f"{node_namespace.rsplit('/', 1)[0]}/{name}"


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
