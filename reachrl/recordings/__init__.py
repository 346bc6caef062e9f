"""Demonstrations from what a robot records: joint states in ROS bags
(:mod:`.rosbag`), hand poses turned into joint angles (:mod:`.hand_poses`),
and the report of what was recorded (:mod:`.inspect`)."""

from .hand_poses import joint_recording, read_hand_poses
from .rosbag import read_bags

__all__ = ["joint_recording", "read_bags", "read_hand_poses"]
