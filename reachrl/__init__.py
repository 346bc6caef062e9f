"""reachrl: improve demonstrated robot reaching movements by reinforcement learning.

An implementation of Guenter, Hersch, Calinon & Billard (2007), *Reinforcement
learning for imitating constrained reaching movements*, with a Rust core.
"""

from .demos import Demonstrations
from .ds import DynamicalSystem, Trajectory, gamma, joint_limit_factor
from .gmr import GMR, ModulationBasis
from .nac import Interrupted, LearningResult, NACConfig, Task, learn, learn_many
from .robot import IKResult, Robot, URDFError
from .scene import Box, Capsule, Cylinder, Scene, Sphere

__all__ = [
    "Box",
    "Capsule",
    "Cylinder",
    "Demonstrations",
    "DynamicalSystem",
    "GMR",
    "IKResult",
    "Interrupted",
    "LearningResult",
    "NACConfig",
    "Task",
    "learn",
    "learn_many",
    "ModulationBasis",
    "Robot",
    "Scene",
    "Sphere",
    "Trajectory",
    "URDFError",
    "gamma",
    "joint_limit_factor",
]
__version__ = "0.1.0"
