"""Demonstrations from what a robot records: joint states in ROS bags
(:mod:`.rosbag`), hand poses turned into joint angles (:mod:`.hand_poses`),
and the report of what was recorded (:mod:`.inspect`)."""
