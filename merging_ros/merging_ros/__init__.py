"""The ROS side every node package shares: topic names with their QoS, message conversions, the node runner."""
