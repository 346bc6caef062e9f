"""reachrl: improve demonstrated robot reaching movements by reinforcement learning.

An implementation of Guenter, Hersch, Calinon & Billard (2007), *Reinforcement
learning for imitating constrained reaching movements*, with a Rust core.
"""

from .ds import DynamicalSystem, Trajectory, gamma, joint_limit_factor
from .robot import IKResult, Robot, URDFError
from .scene import Box, Capsule, Cylinder, Scene, Sphere

__all__ = [
    "Box",
    "Capsule",
    "Cylinder",
    "DynamicalSystem",
    "IKResult",
    "Robot",
    "Scene",
    "Sphere",
    "Trajectory",
    "URDFError",
    "gamma",
    "joint_limit_factor",
]
__version__ = "0.1.0"
