"""reachrl: improve demonstrated robot reaching movements by reinforcement learning.

An implementation of Guenter, Hersch, Calinon & Billard (2007), *Reinforcement
learning for imitating constrained reaching movements*, with a Rust core.

The names below are imported when first used, so ``import reachrl`` (and the
``reachrl`` command's ``--help``) stays fast.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .controllers import JointTrajectory
    from .imitation import GMR, Demonstrations, ModulationBasis, Recording, ResampleOptions
    from .learning import Interrupted, LearningResult, NACConfig, Task, learn, learn_many
    from .recordings import joint_recording, read_bags, read_hand_poses
    from .taskfile import TaskFileError, TaskSetup, load_task
    from .world import (
        Box,
        Capsule,
        Cylinder,
        DynamicalSystem,
        IKResult,
        Robot,
        Scene,
        Sphere,
        Trajectory,
        URDFError,
        gamma,
        joint_limit_factor,
    )

#: Public name -> the subpackage that exports it.
_HOME = {
    **dict.fromkeys(["Demonstrations", "GMR", "ModulationBasis", "Recording", "ResampleOptions"], "imitation"),
    **dict.fromkeys(["joint_recording", "read_bags", "read_hand_poses"], "recordings"),
    "JointTrajectory": "controllers",
    **dict.fromkeys(["Interrupted", "LearningResult", "NACConfig", "Task", "learn", "learn_many"], "learning"),
    **dict.fromkeys(["TaskFileError", "TaskSetup", "load_task"], "taskfile"),
    **dict.fromkeys(
        ["Box", "Capsule", "Cylinder", "DynamicalSystem", "IKResult", "Robot", "Scene", "Sphere", "Trajectory", "URDFError"],
        "world",
    ),
    **dict.fromkeys(["gamma", "joint_limit_factor"], "world"),
}

__all__ = [
    "Box",
    "Capsule",
    "Cylinder",
    "Demonstrations",
    "DynamicalSystem",
    "GMR",
    "IKResult",
    "Interrupted",
    "JointTrajectory",
    "LearningResult",
    "ModulationBasis",
    "NACConfig",
    "Recording",
    "ResampleOptions",
    "Robot",
    "Scene",
    "Sphere",
    "Task",
    "TaskFileError",
    "TaskSetup",
    "Trajectory",
    "URDFError",
    "gamma",
    "joint_limit_factor",
    "joint_recording",
    "learn",
    "learn_many",
    "load_task",
    "read_bags",
    "read_hand_poses",
]
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    if name in _HOME:
        value = getattr(import_module(f".{_HOME[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'reachrl' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOME])
