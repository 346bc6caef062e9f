"""What leaves reachrl for a robot's controller: the learned movement as a
``trajectory_msgs/JointTrajectory`` (:mod:`.joint_trajectory`)."""

from .joint_trajectory import JointTrajectory

__all__ = ["JointTrajectory"]
