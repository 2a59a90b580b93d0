from pathlib import Path

from ament_index_python.packages import get_package_share_directory

from merging_bringup.message_definitions import DELIMITER, schema_text


def test_joint_trajectory_schema_is_built_like_rosbag2():
    text = schema_text("trajectory_msgs/msg/JointTrajectory")
    headers = [line for line in text.splitlines() if line.startswith("MSG: ")]
    assert headers == [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
        "MSG: trajectory_msgs/JointTrajectoryPoint",
        "MSG: builtin_interfaces/Duration",
    ]
    share = get_package_share_directory("trajectory_msgs")
    top = Path(share, "msg", "JointTrajectory.msg").read_text()
    assert text.startswith(top)
    assert f"\n\n{DELIMITER}\nMSG: std_msgs/Header\n" in text  # .msg files end in a newline: blank line first


def test_each_dependency_appears_once():
    text = schema_text("merging_interfaces/msg/PlanMergeEvent")
    headers = [line for line in text.splitlines() if line.startswith("MSG: ")]
    assert len(headers) == len(set(headers))
    assert headers[0] == "MSG: merging_interfaces/MergePlan"  # sorted: MergePlan < MergeRequest < std_msgs/Header
    assert "MSG: merging_interfaces/DockingApproach" in headers
