"""reachrl: improve demonstrated robot reaching movements by reinforcement learning.

An implementation of Guenter, Hersch, Calinon & Billard (2007), *Reinforcement
learning for imitating constrained reaching movements*, with a Rust core.
"""

from .ds import DynamicalSystem, Trajectory, gamma, joint_limit_factor

__all__ = ["DynamicalSystem", "Trajectory", "gamma", "joint_limit_factor"]
__version__ = "0.1.0"
