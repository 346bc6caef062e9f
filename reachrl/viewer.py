"""Any result reachrl wrote, opened as views: a demo's ``demo_*.npz``, a
``reachrl learn`` folder (its best learner, or one ``runs/learner_*.npz``)
or an experiment's folder (a view for each start, plate position or rule).
The ``reachrl view`` command's reader."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._io import read_json
from .learning.result import LearningResult
from .views.html import FRAMES_PER_VIEW, result_view

if TYPE_CHECKING:
    import plotly.graph_objects as go

    from .paper.catalogue import TaskName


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
        return _demo_view(p)
    marker = _json_object(folder / "settings.json") if (folder / "settings.json").exists() else None
    if marker is not None and "task_file" in marker:
        from .taskfile.load import load_task

        if not isinstance(marker["task_file"], str):
            raise ValueError(f"{folder / 'settings.json'}: task_file must be the task file's path, got {marker['task_file']!r}")
        setup = load_task(marker["task_file"])
        if p.suffix == ".npz":
            r = LearningResult.load(p)
            return {p.stem: result_view(setup.task, r, f"{setup.task.name}, {p.stem}: {r.trials} trials")}, setup.task.name
        best = _json_object(folder / "summary.json").get("best_learner")
        if isinstance(best, bool) or not isinstance(best, int) or not 0 <= best < setup.learners:
            raise ValueError(f"{folder / 'summary.json'}: best_learner must be a learner index, got {best!r}")
        r = LearningResult.load(folder / "runs" / f"learner_{best:04d}.npz")
        label = f"{setup.task.name}, best learner ({best}): {r.trials} trials"
        return {label: result_view(setup.task, r, label)}, setup.task.name
    if marker is not None:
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


def _json_object(path: Path) -> dict[str, Any]:
    """A JSON file that must hold an object (what reachrl writes)."""
    try:
        data = read_json(path)
    except ValueError as exc:
        raise ValueError(f"{path}: not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def _demo_view(p: Path) -> tuple[dict[str, go.Figure], str]:
    """A demo's result on the task it ran: the config file it was given, if
    any, is in the demo's JSON beside it."""
    from .paper import tasks
    from .paper.config import default_config, load_config

    stem = p.stem.removeprefix("demo_")
    if stem not in ("box", "chess"):
        raise ValueError(f"{p}: not a demo result (demo_box.npz or demo_chess.npz)")
    name: TaskName = "box" if stem == "box" else "chess"
    summary = p.with_suffix(".json")
    config_file = _json_object(summary).get("config_file") if summary.exists() else None
    if config_file is not None and not isinstance(config_file, str):
        raise ValueError(f"{summary}: config_file must be a path, got {config_file!r}")
    cfg = default_config(name) if config_file is None else load_config(config_file, task=name)
    task = tasks.box_task(config=cfg) if name == "box" else tasks.chess_task(start=tasks.chess_starts()[-1], config=cfg)
    r = LearningResult.load(p)
    return {f"demo {name}": result_view(task, r, f"demo {name}: {r.trials} trials")}, f"reachrl demo {name}"
