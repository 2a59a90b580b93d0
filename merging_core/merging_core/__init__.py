"""ROS-free planning core: kinematics, dynamics, force distribution, time scaling, verification (SI units)."""
