"""Any result reachrl wrote, opened as views: a demo's ``demo_*.npz``, a
``reachrl learn`` folder (its best learner, or one ``runs/learner_*.npz``)
or an experiment's folder (a view for each start, plate position or rule).
The ``reachrl view`` command's reader."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from ._io import read_json
from .learning.result import LearningResult
from .views.html import FRAMES_PER_VIEW, result_view

if TYPE_CHECKING:
    import plotly.graph_objects as go


def views_of(path: str | os.PathLike[str]) -> tuple[dict[str, go.Figure], str]:
    """The views of what ``reachrl demo``, ``learn`` or ``experiment`` wrote
    at ``path`` (a result ``.npz`` or its folder), and a page title.

    Returns
    -------
    (dict, str)
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"no result {os.fspath(path)!r}")
    folder = p if p.is_dir() else p.parent
    if p.suffix == ".npz" and folder.name == "runs" and (folder.parent / "settings.json").exists():
        folder = folder.parent  # one learner of a learn or experiment folder
    if p.suffix == ".npz" and p.name.startswith("demo_"):
        from .paper import tasks

        name = p.stem.removeprefix("demo_")
        task = tasks.box_task() if name == "box" else tasks.chess_task(start=tasks.chess_starts()[-1])
        r = LearningResult.load(p)
        return {f"demo {name}": result_view(task, r, f"demo {name}: {r.trials} trials")}, f"reachrl demo {name}"
    if (folder / "settings.json").exists() and "task_file" in read_json(folder / "settings.json"):
        from .taskfile.load import load_task

        setup = load_task(read_json(folder / "settings.json")["task_file"])
        if p.suffix == ".npz":
            r = LearningResult.load(p)
            return {p.stem: result_view(setup.task, r, f"{setup.task.name}, {p.stem}: {r.trials} trials")}, setup.task.name
        best = int(read_json(folder / "summary.json")["best_learner"])
        r = LearningResult.load(folder / "runs" / f"learner_{best:04d}.npz")
        label = f"{setup.task.name}, best learner ({best}): {r.trials} trials"
        return {label: result_view(setup.task, r, label)}, setup.task.name
    if (folder / "settings.json").exists():
        from .paper.experiments.registry import scenarios, stored_settings

        name, settings = stored_settings(folder)
        views = {}
        for label, (task, key) in scenarios(name, settings).items():
            file = folder / "runs" / f"{key}.npz"
            if file.exists():
                r = LearningResult.load(file)
                views[label] = result_view(task, r, f"{name}, {label}: {r.trials} trials", frames=FRAMES_PER_VIEW)
        if not views:
            raise ValueError(f"{folder} holds no stored learner of experiment {name} yet")
        return views, f"reachrl experiment {name}"
    raise ValueError(
        f"{os.fspath(path)} is not a result of reachrl demo (demo_*.npz), learn or experiment (a folder with settings.json)"
    )
