"""A user's task file (TOML): the robot, the demonstrations, the model,
the task, the scene and the learner in one file, read and validated
(``load``, with ``tables`` reading one table key by key), and what the
``check`` and ``learn`` commands do with it (``run``)."""

from .load import TaskSetup, load_task
from .tables import TaskFileError

__all__ = ["TaskFileError", "TaskSetup", "load_task"]
