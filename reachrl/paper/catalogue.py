"""The paper's experiments by name, with the task each runs: the one list the
command line, the experiments and the report share. It imports nothing, so
``reachrl --help`` answers at once."""

from __future__ import annotations

from typing import Literal

#: The paper's two tasks.
TaskName = Literal["box", "chess"]

#: Experiment name -> the task it runs, in report order.
EXPERIMENT_TASKS: dict[str, TaskName] = {
    "fig7": "box",
    "fig8": "box",
    "fig9": "box",
    "fig15": "box",
    "fig13": "chess",
    "variants": "box",
    "clearance": "box",
    "convergence": "box",
    "optimisers": "box",
    "late-obstacle": "box",
}
