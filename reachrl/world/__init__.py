"""The arm and its world (paper section 2.2): the robot read from its URDF,
the obstacles and forbidden volumes, and the dynamical system that moves the
arm toward its goal; thin over the Rust core."""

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
