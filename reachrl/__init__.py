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
    from .demos import Demonstrations
    from .ds import DynamicalSystem, Trajectory, gamma, joint_limit_factor
    from .gmr import GMR, ModulationBasis
    from .learning_result import LearningResult
    from .nac import Interrupted, NACConfig, learn, learn_many
    from .robot import IKResult, Robot, URDFError
    from .scene import Box, Capsule, Cylinder, Scene, Sphere
    from .task import Task
    from .task_file import TaskFileError, TaskSetup, load_task

#: Public name -> the module that defines it.
_HOME = {
    "Demonstrations": "demos",
    "DynamicalSystem": "ds",
    "Trajectory": "ds",
    "gamma": "ds",
    "joint_limit_factor": "ds",
    "GMR": "gmr",
    "ModulationBasis": "gmr",
    "Interrupted": "nac",
    "LearningResult": "learning_result",
    "NACConfig": "nac",
    "Task": "task",
    "learn": "nac",
    "learn_many": "nac",
    "IKResult": "robot",
    "Robot": "robot",
    "URDFError": "robot",
    "Box": "scene",
    "Capsule": "scene",
    "Cylinder": "scene",
    "Scene": "scene",
    "Sphere": "scene",
    "TaskFileError": "task_file",
    "TaskSetup": "task_file",
    "load_task": "task_file",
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
    "LearningResult",
    "ModulationBasis",
    "NACConfig",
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
    "learn",
    "learn_many",
    "load_task",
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
