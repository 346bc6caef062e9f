"""The paper's experiments (section 3), each a function that runs
its learners, writes its results and draws its figures.

Every learner's result is written to its own file under ``OUT/runs/`` as it
finishes (atomically), so an interrupted experiment resumes where it stopped:
run it again with the same arguments and only the missing learners run. Each
learner's random streams come from ``(seed, learner index)`` with a fixed
index per (point, run), so results do not depend on threads or resumption.
An experiment ends by writing ``summary.json`` (the figures of merit),
``data.npz`` (per-learner arrays) and its figures (PNG and PDF).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from . import tasks
from .catalogue import EXPERIMENT_TASKS
from .config import Config, ExperimentConfig, TaskName, default_config
from .nac import NACConfig, learn_many
from .results import read_json, write_json, write_npz
from .run_store import Record, RunStore
from .scene import Box
from .task import Task


def _plots() -> ModuleType:
    """The figures module, imported when the first figure is drawn:
    matplotlib costs about half a second, which ``reachrl --help`` must not pay."""
    from . import plots

    return plots


#: The six starts shown in the trajectory panels and histograms (1-based, as in the paper).
SELECTED_STARTS = (1, 5, 9, 13, 17, 21)


@dataclass(frozen=True)
class Job:
    """One learner of an experiment: ``key`` names its result file; ``method``
    and ``settings`` choose the learner (the NAC by default)."""

    key: str
    task: Task
    config: NACConfig
    learner: int
    method: str = "nac"
    settings: Any = None


def run_jobs(s: Settings, store: RunStore, jobs: Sequence[Job], description: str) -> list[Record]:
    """Run the jobs whose results are not stored yet (here, or on the Dask
    cluster of ``s.executor``), saving each as it finishes; return every
    job's stored result in order."""
    pending_all = [j for j in jobs if not store.has(j.key)]
    # one batch per learner kind (the black-box methods run outside the NAC's batch)
    for kind in dict.fromkeys((j.method, j.settings) for j in pending_all):
        pending = [j for j in pending_all if (j.method, j.settings) == kind]
        learn_many(
            [j.task for j in pending],
            [j.config for j in pending],
            seed=s.seed,
            learners=[j.learner for j in pending],
            progress=s.progress,
            description=description if kind[0] == "nac" else f"{description} ({kind[0]})",
            on_result=lambda i, r, pending=pending: store.save(pending[i].key, r),  # type: ignore[misc]
            executor=s.executor if kind[0] == "nac" else None,
            threads=s.threads if kind[0] == "nac" else None,
            method=kind[0],  # type: ignore[arg-type]
            settings=kind[1],
        )
    return [store.load(j.key) for j in jobs]


@dataclass(frozen=True)
class Settings:
    """What every experiment takes from the command line."""

    config: Config
    out: Path
    seed: int = 0
    threads: int | None = None
    runs: int | None = None
    quick: bool = False
    progress: bool = True
    #: The settings marker the store writes with the first result (see :class:`RunStore`).
    marker: tuple[Path, dict[str, Any]] | None = None
    #: A ``dask.distributed.Client`` to run the learners on, or None for this machine.
    executor: Any = None

    def store(self) -> RunStore:
        """The store of this experiment's learners, under ``out/runs``."""
        return RunStore(self.out / "runs", self.marker)

    @property
    def experiment(self) -> ExperimentConfig:
        e = self.config.experiment
        if self.quick:
            e = replace(
                e,
                runs=min(e.runs, 3),
                grid=min(e.grid, 3),
                grid_runs=min(e.grid_runs, 2),
                starts=min(e.starts, 5),
                sweep_runs=min(e.sweep_runs, 3),
                chess_runs=min(e.chess_runs, 3),
            )
        if self.runs is not None:
            e = replace(e, runs=self.runs, grid_runs=self.runs, sweep_runs=self.runs, chess_runs=self.runs)
        return e

    @property
    def nac(self) -> NACConfig:
        return self.config.nac.replace(max_trials=min(self.config.nac.max_trials, 3000)) if self.quick else self.config.nac


def _stats(records: Sequence[Record], max_trials: int) -> dict[str, Any]:
    """Success and trial counts of a group of learners, and how long they took.

    ``touching`` counts the learners whose final dynamical-system path has a
    blocked step (slid along an obstacle); ``ds_within_d`` those whose final
    dynamical-system path ends within the success distance.
    """
    trials = np.array([int(r["trials"]) for r in records])
    ok = np.array([bool(r["success"]) for r in records])
    walls = np.array([float(r["wall_time"]) for r in records])
    return {
        "runs": len(records),
        "solved": int(ok.sum()),
        "median_trials": float(np.median(trials)),
        "mean_trials": float(trials.mean()),
        "std_trials": float(trials.std()),
        "mean_trials_solved": float(trials[ok].mean()) if ok.any() else None,
        "solved_within_2000": int((ok & (trials <= 2000)).sum()),
        "first_trial": int((ok & (trials == 1)).sum()),
        "mean_wall_time_s": float(walls.mean()),
        "total_trials": int(trials.sum()),
        "total_wall_time_s": float(walls.sum()),
        "touching": int(sum(bool(np.any(r["ds_blocked"])) for r in records)),
        "max_trials": max_trials,
    }


def _finish(out: Path, name: str, summary: dict[str, Any], arrays: dict[str, Any]) -> dict[str, Any]:
    summary = {"experiment": name, **summary}
    _plots().close_all()  # the figures are saved; an experiment opens dozens
    write_npz(out / "data.npz", **arrays)
    write_json(out / "summary.json", summary)
    return summary


def _settings_dict(s: Settings, **extra: Any) -> dict[str, Any]:
    return {"seed": s.seed, "quick": s.quick, "nac": s.nac.to_dict(), "experiment": vars(s.experiment), **extra}


# -- Fig 6 / 7 -----------------------------------------------------------------
def fig7(s: Settings) -> dict:
    """Box task, one obstacle, ``runs`` learners stopped by distance and as
    many by reward convergence (ds+rl), and ``runs`` learners of RL alone:
    Fig 6 (paths in 3D) and Fig 7 (mean reward curves with the mean trials
    of each stop)."""
    out = s.out
    task = tasks.box_task(config=s.config)
    e = s.experiment
    store = s.store()
    cfg_d = s.nac.replace(stop="distance")
    cfg_c = s.nac.replace(stop="convergence")
    cfg_rl = s.nac.replace(stop="distance", mode="rl")
    jobs = [Job(f"distance_{r:03d}", task, cfg_d, r) for r in range(e.runs)]
    jobs += [Job(f"convergence_{r:03d}", task, cfg_c, 1000 + r) for r in range(e.runs)]
    jobs += [Job(f"rl_{r:03d}", task, cfg_rl, 2000 + r) for r in range(e.runs)]
    t0 = time.perf_counter()
    recs = run_jobs(s, store, jobs, "fig7")
    dist, conv, rl = recs[: e.runs], recs[e.runs : 2 * e.runs], recs[2 * e.runs :]
    plate = tasks.default_plate(s.config)
    unlearned = task.hand_path(task.rollout().positions)
    _plots().fig6(task, unlearned, dist[0], conv[0], path=out / "fig6")
    _plots().fig7(dist, conv, cfg_c.success_distance, path=out / "fig7")
    summary = {
        "distance_stop": _stats(dist, cfg_d.max_trials),
        "convergence_stop": _stats(conv, cfg_c.max_trials),
        "rl_alone": _stats(rl, cfg_rl.max_trials),
        # the noise-free reward of the means at the stop, not the last noisy trial's
        "convergence_final_evaluation_mean": float(np.mean([r["evaluation_rewards"][-1] for r in conv])),
        "convergence_ds_within_d": int(sum(float(r["ds_distance"]) < cfg_c.success_distance for r in conv)),
        "convergence_modulation_within_d": int(sum(float(r["modulation_distance"]) < cfg_c.success_distance for r in conv)),
        "plate": {
            "center": list(map(float, plate.center)),
            "yaw_deg": float(np.degrees(plate.rpy[2])),
        },
        "wall_time_s": time.perf_counter() - t0,
        "settings": _settings_dict(s),
    }
    arrays = {
        "distance_trials": np.array([r["trials"] for r in dist]),
        "convergence_trials": np.array([r["trials"] for r in conv]),
        "rl_trials": np.array([r["trials"] for r in rl]),
        "unlearned_hand": unlearned,
    }
    return _finish(out, "fig7", summary, arrays)


# -- Fig 8 ---------------------------------------------------------------------
def fig8_positions(plate: Box, grid: int, step: float) -> list[tuple[float, float, Box]]:
    """Plate positions on a ``grid`` x ``grid`` lattice (``step`` metres) in the
    vertical plane through the plate across the path: (across, up, plate)."""
    yaw = plate.rpy[2]
    across = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    offsets = (np.arange(grid) - (grid - 1) / 2) * step
    out = []
    for up in offsets:
        for side in offsets:
            centre = np.asarray(plate.center) + side * across + np.array([0.0, 0.0, up])
            out.append((float(side), float(up), replace(plate, center=tuple(map(float, centre)))))
    return out


def fig8(s: Settings) -> dict:
    """The plate moved over a grid in the vertical plane across the path,
    ``grid_runs`` learners per position (ds+rl): a heat map of mean trials."""
    out = s.out
    e = s.experiment
    cfg = s.config
    positions = fig8_positions(tasks.default_plate(cfg), e.grid, e.grid_step)
    jobs, valid = [], []
    for p, (_, _, plate) in enumerate(positions):
        try:
            task = tasks.box_task(obstacle=plate, config=cfg)
        except ValueError:  # the start is inside the moved plate
            valid.append(False)
            continue
        if task.in_collision(task.goal):
            valid.append(False)
            continue
        valid.append(True)
        jobs += [Job(f"pos{p:03d}_{r:03d}", task, s.nac, p * 1000 + r) for r in range(e.grid_runs)]
    t0 = time.perf_counter()
    recs = run_jobs(s, s.store(), jobs, "fig8")
    mean = np.full(len(positions), np.nan)
    solved = np.full(len(positions), np.nan)
    it = iter(recs)
    for p, ok in enumerate(valid):
        if ok:
            chunk = [next(it) for _ in range(e.grid_runs)]
            mean[p] = np.mean([r["trials"] for r in chunk])
            solved[p] = np.mean([bool(r["success"]) for r in chunk])
    side = np.array([p[0] for p in positions]).reshape(e.grid, e.grid)
    up = np.array([p[1] for p in positions]).reshape(e.grid, e.grid)
    _plots().fig8(side, up, mean.reshape(e.grid, e.grid), solved.reshape(e.grid, e.grid), path=out / "fig8")
    summary = {
        "positions": len(positions),
        "valid_positions": int(sum(valid)),
        "mean_trials": [None if np.isnan(m) else float(m) for m in mean],
        "solved_fraction": [None if np.isnan(x) else float(x) for x in solved],
        "positions_mostly_solved": int(np.nansum(solved >= 0.5)),
        "wall_time_s": time.perf_counter() - t0,
        "settings": _settings_dict(s),
    }
    return _finish(out, "fig8", summary, {"side": side, "up": up, "mean_trials": mean, "solved": solved})


# -- start sweeps: Figs 9-11, 15 (box) and 12-14 (chess) ------------------------
def _sweep(
    s: Settings, name: str, make_task: Callable[[np.ndarray], Task], starts: np.ndarray, runs: int, cfg: NACConfig
) -> tuple[list[list[Record]], list[Task]]:
    task_list = [make_task(st) for st in starts]
    jobs = [Job(f"start{i + 1:02d}_{r:03d}", t, cfg, i * 1000 + r) for i, t in enumerate(task_list) for r in range(runs)]
    recs = run_jobs(s, s.store(), jobs, name)
    return [recs[i * runs : (i + 1) * runs] for i in range(len(starts))], task_list


def _selected(n: int) -> list[int]:
    return [i for i in SELECTED_STARTS if i <= n] if n >= 21 else sorted({1, (n + 1) // 2, n})


def box_sweep(s: Settings, mode: str) -> dict:
    """Box task from the starts of a vertical line, ``sweep_runs`` learners
    each, in ``mode`` ("rl": Figs 9-11; "ds+rl": Fig 15)."""
    e = s.experiment
    cfg = s.nac.replace(mode=mode)
    name = "fig9" if mode == "rl" else "fig15"
    starts = tasks.box_starts(e.starts)
    t0 = time.perf_counter()
    groups, task_list = _sweep(s, name, lambda st: tasks.box_task(start=st, config=s.config), starts, e.sweep_runs, cfg)
    per_start = [_stats(g, cfg.max_trials) for g in groups]
    sel = _selected(len(starts))
    key = "modulation_hand" if mode == "rl" else "ds_hand"
    _plots().sweep_statistics(groups, title=f"box task, {mode}: trials to a solution", path=s.out / name)
    _plots().trajectory_panels(
        task_list, groups, sel, key, title=f"box task, {mode}", path=s.out / ("fig10" if mode == "rl" else "fig15_paths")
    )
    _plots().histograms(groups, sel, cfg.max_trials, path=s.out / ("fig11" if mode == "rl" else "fig15_hist"))
    clears = [bool(not t.rollout().blocked.any()) for t in task_list]
    all_recs = [r for g in groups for r in g]
    summary = {
        "mode": mode,
        "starts": starts.tolist(),
        "per_start": per_start,
        "unlearned_path_clears_plate": clears,
        "overall": _stats(all_recs, cfg.max_trials),
        "wall_time_s": time.perf_counter() - t0,
        "settings": _settings_dict(s),
    }
    arrays = {
        "trials": np.array([[r["trials"] for r in g] for g in groups]),
        "success": np.array([[bool(r["success"]) for r in g] for g in groups]),
    }
    return _finish(s.out, name, summary, arrays)


def chess_sweep(s: Settings) -> dict:
    """Chess task from the starts of a horizontal line, ``chess_runs``
    learners each (ds+rl): Figs 12-14."""
    e = s.experiment
    cfg = s.nac
    starts = tasks.chess_starts(e.starts)
    t0 = time.perf_counter()
    groups, task_list = _sweep(s, "fig13", lambda st: tasks.chess_task(start=st, config=s.config), starts, e.chess_runs, cfg)
    sel = _selected(len(starts))
    _plots().sweep_statistics(groups, title="chess task, ds+rl: trials to a solution", path=s.out / "fig13")
    _plots().trajectory_panels(task_list, groups, sel, "ds_hand", title="chess task", path=s.out / "fig12")
    _plots().histograms(groups, sel, cfg.max_trials, path=s.out / "fig14")
    above = [[bool(r["success"]) and float(np.max(r["ds_hand"][:, 2])) > tasks.WALL_TOP for r in g] for g in groups]
    all_recs = [r for g in groups for r in g]
    summary = {
        "starts": starts.tolist(),
        "per_start": [{**_stats(g, cfg.max_trials), "from_above": int(sum(a))} for g, a in zip(groups, above)],
        "overall": _stats(all_recs, cfg.max_trials),
        "success_rate": float(np.mean([bool(r["success"]) for r in all_recs])),
        "wall_time_s": time.perf_counter() - t0,
        "settings": _settings_dict(s),
    }
    arrays = {
        "trials": np.array([[r["trials"] for r in g] for g in groups]),
        "success": np.array([[bool(r["success"]) for r in g] for g in groups]),
    }
    return _finish(s.out, "fig13", summary, arrays)


# -- the paper's literal rules beside the defaults -------------------------------
#: name: (NACConfig changes, DS changes). The paper gives alpha_learn only as
#: a number in [0, 1], so the plain step is tried at four decades of it. Each
#: variant's position here fixes its learners' random streams, so new
#: variants are appended.
VARIANTS: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "default": ({}, {}),
    "per-step noise (eq 15)": ({"exploration": "step"}, {}),
    "plain step (eq 30), alpha_learn 0.1": ({"step": "plain", "alpha_learn": 0.1}, {}),
    "freezing contact": ({}, {"contact": "freeze"}),
    "plain step (eq 30), alpha_learn 0.001": ({"step": "plain", "alpha_learn": 0.001}, {}),
    "plain step (eq 30), alpha_learn 0.01": ({"step": "plain", "alpha_learn": 0.01}, {}),
    "plain step (eq 30), alpha_learn 1": ({"step": "plain", "alpha_learn": 1.0}, {}),
}


def variants(s: Settings) -> dict:
    """Each literal paper rule alone on the box task (ds+rl, ``runs``
    learners), beside the defaults, so a reader sees what each choice does."""
    e = s.experiment
    t0 = time.perf_counter()
    jobs, names = [], []
    for v, (name, (nac_changes, ds_changes)) in enumerate(VARIANTS.items()):
        cfg = s.config if not ds_changes else s.config.replace(ds=replace(s.config.ds, **ds_changes))
        task = tasks.box_task(config=cfg)
        nac = s.nac.replace(**nac_changes)
        names.append(name)
        jobs += [Job(f"variant{v}_{r:03d}", task, nac, v * 1000 + r) for r in range(e.runs)]
    recs = run_jobs(s, s.store(), jobs, "variants")
    rows = {name: _stats(recs[i * e.runs : (i + 1) * e.runs], s.nac.max_trials) for i, name in enumerate(names)}
    _plots().variant_bars(rows, path=s.out / "variants")
    summary = {
        "variants": rows,
        "changes": {k: {"nac": a, "ds": b} for k, (a, b) in VARIANTS.items()},
        "wall_time_s": time.perf_counter() - t0,
        "settings": _settings_dict(s),
    }
    return _finish(
        s.out,
        "variants",
        summary,
        {"trials": np.array([[r["trials"] for r in recs[i * e.runs : (i + 1) * e.runs]] for i in range(len(names))])},
    )


#: name: NACConfig changes of the clearance experiment, beyond the paper.
CLEARANCE_RULES: dict[str, dict[str, Any]] = {
    "distance only (the paper's rule)": {},
    "clearance 5 mm": {"clearance": 0.005},
    "clearance 5 mm, contact term c4 = 10": {"clearance": 0.005, "c4": 10.0},
    # what NACConfig() does on a new task: the paper's tasks switch these off
    "the package defaults: no blocked step, c4 = 10, floor 0.1 rad/s": {"clearance": 0.0, "c4": 10.0, "sigma_min": None},
}


def clearance(s: Settings) -> dict[str, Any]:
    """The box task (ds+rl, ``runs`` learners a rule) under success rules
    that forbid sliding along the plate: how often and how fast each learns
    a clear path, and how much room its final paths leave."""
    e = s.experiment
    t0 = time.perf_counter()
    task = tasks.box_task(config=s.config)
    jobs = [
        Job(f"rule{v}_{r:03d}", task, s.nac.replace(**changes), v * 1000 + r)
        for v, changes in enumerate(CLEARANCE_RULES.values())
        for r in range(e.runs)
    ]
    recs = run_jobs(s, s.store(), jobs, "clearance")
    rows = {}
    for i, name in enumerate(CLEARANCE_RULES):
        group = recs[i * e.runs : (i + 1) * e.runs]
        rows[name] = {
            **_stats(group, s.nac.max_trials),
            "median_clearance_mm": float(1000 * np.median([float(r["ds_clearance"]) for r in group])),
        }
    summary = {"rules": rows, "changes": CLEARANCE_RULES, "wall_time_s": time.perf_counter() - t0, "settings": _settings_dict(s)}
    return _finish(s.out, "clearance", summary, {"trials": np.array([[int(r["trials"]) for r in recs]])})


#: The weights of the dynamical-system term the convergence experiment compares.
CONVERGENCE_WEIGHTS = (0.0, 1.0, 2.0, 4.0)


def convergence(s: Settings) -> dict[str, Any]:
    """The box task with the convergence stop (ds+rl, ``runs`` learners a
    weight) for each weight of the reward's dynamical-system term: whether
    the dynamical-system path still succeeds when learning stops, and when
    it stops."""
    e = s.experiment
    t0 = time.perf_counter()
    task = tasks.box_task(config=s.config)
    cfgs = [s.nac.replace(stop="convergence", ds_weight=w) for w in CONVERGENCE_WEIGHTS]
    jobs = [Job(f"w{v}_{r:03d}", task, cfg, v * 1000 + r) for v, cfg in enumerate(cfgs) for r in range(e.runs)]
    recs = run_jobs(s, s.store(), jobs, "convergence")
    rows = {}
    for i, w in enumerate(CONVERGENCE_WEIGHTS):
        group = recs[i * e.runs : (i + 1) * e.runs]
        rows[f"{w:g}"] = {
            **_stats(group, s.nac.max_trials),
            "ds_within_d": int(sum(float(r["ds_distance"]) < s.nac.success_distance for r in group)),
            "modulation_within_d": int(sum(float(r["modulation_distance"]) < s.nac.success_distance for r in group)),
            "median_ds_distance": float(np.median([float(r["ds_distance"]) for r in group])),
        }
    summary = {"weights": rows, "wall_time_s": time.perf_counter() - t0, "settings": _settings_dict(s)}
    return _finish(s.out, "convergence", summary, {"trials": np.array([int(r["trials"]) for r in recs])})


def _optimisers(s: Settings) -> dict[str, Any]:
    from .optimiser_study import optimisers  # it builds on this module's helpers

    return optimisers(s)


def _late_obstacle(s: Settings) -> dict[str, Any]:
    from .late_obstacle import late_obstacle

    return late_obstacle(s)


_RUNNERS: dict[str, Callable[[Settings], dict[str, Any]]] = {
    "fig7": fig7,
    "fig8": fig8,
    "fig9": lambda s: box_sweep(s, "rl"),
    "fig15": lambda s: box_sweep(s, "ds+rl"),
    "fig13": chess_sweep,
    "variants": variants,
    "clearance": clearance,
    "convergence": convergence,
    "optimisers": _optimisers,
    "late-obstacle": _late_obstacle,
}

#: Experiment name -> (its task, the function that runs it).
EXPERIMENTS: dict[str, tuple[TaskName, Callable[[Settings], dict[str, Any]]]] = {
    name: (task, _RUNNERS[name]) for name, task in EXPERIMENT_TASKS.items()
}


def run(name: str, out: str | os.PathLike[str], config: Config | None = None, **kw: Any) -> dict[str, Any]:
    """Run experiment ``name`` (a key of :data:`EXPERIMENTS`, or "all")
    writing under ``out``; ``config`` defaults to the task's shipped one.
    Keyword arguments go to :class:`Settings` (seed, threads, runs, quick,
    progress)."""
    if name == "all":
        t0 = time.perf_counter()
        parts = {
            n: run(n, Path(out) / n, config if config is None or config.task == EXPERIMENTS[n][0] else None, **kw)
            for n in EXPERIMENTS
        }
        summary = {
            "experiment": "all",
            "wall_time_s": time.perf_counter() - t0,
            "parts": {n: p["wall_time_s"] for n, p in parts.items()},
        }
        write_json(Path(out) / "summary.json", summary)
        return summary
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; choose from {sorted([*EXPERIMENTS, 'all'])}")
    task_name, fn = EXPERIMENTS[name]
    cfg = default_config(task_name) if config is None else config
    if cfg.task != task_name:
        raise ValueError(f"experiment {name} runs the {task_name} task but the config is for {cfg.task!r}")
    settings = Settings(config=cfg, out=Path(out), **kw)
    return fn(_claim(settings, name))


def scenarios(name: str, s: Settings) -> dict[str, tuple[Task, str]]:
    """What a view of experiment ``name`` can show: label -> (its task, the
    key of its first learner's result). Sweeps give their selected starts
    (the paper's figures' six), Fig 8 every usable plate position, the
    comparisons one scenario per rule."""
    e = s.experiment
    cfg = s.config
    if name == "fig7":
        box = tasks.box_task(config=cfg)
        return {"distance stop": (box, "distance_000"), "convergence stop": (box, "convergence_000"), "RL alone": (box, "rl_000")}
    if name == "fig8":
        out = {}
        for p, (side, up, plate) in enumerate(fig8_positions(tasks.default_plate(cfg), e.grid, e.grid_step)):
            try:
                task = tasks.box_task(obstacle=plate, config=cfg)
            except ValueError:
                continue
            if not task.in_collision(task.goal):
                out[f"plate {100 * side:+.0f} cm sideways, {100 * up:+.0f} cm up"] = (task, f"pos{p:03d}_000")
        return out
    if name in ("fig9", "fig15", "fig13"):
        starts = tasks.chess_starts(e.starts) if name == "fig13" else tasks.box_starts(e.starts)
        make = (
            (lambda st: tasks.chess_task(start=st, config=cfg))
            if name == "fig13"
            else (lambda st: tasks.box_task(start=st, config=cfg))
        )
        return {f"start {i}": (make(starts[i - 1]), f"start{i:02d}_000") for i in _selected(len(starts))}
    if name == "variants":
        out = {}
        for v, (label, (_, ds_changes)) in enumerate(VARIANTS.items()):
            c = cfg if not ds_changes else cfg.replace(ds=replace(cfg.ds, **ds_changes))
            out[label] = (tasks.box_task(config=c), f"variant{v}_000")
        return out
    box = tasks.box_task(config=cfg)
    if name == "clearance":
        return {label: (box, f"rule{v}_000") for v, label in enumerate(CLEARANCE_RULES)}
    if name == "convergence":
        return {f"w = {w:g}": (box, f"w{v}_000") for v, w in enumerate(CONVERGENCE_WEIGHTS)}
    if name == "optimisers":
        from .policy_search import METHODS

        return {f"{m}, box ds+rl": (box, f"{m}_g00_000") for m in METHODS}
    if name == "late-obstacle":
        from .late_obstacle import scenarios as late_scenarios

        return late_scenarios(s)
    raise ValueError(f"unknown experiment {name!r}; choose from {sorted(EXPERIMENTS)}")


def stored_settings(out: str | os.PathLike[str]) -> tuple[str, Settings]:
    """The experiment name and settings that wrote the results in ``out``
    (its ``settings.json``), to look at them again.

    Returns
    -------
    (str, Settings)
    """
    from .config import Config, merge

    marker = read_json(Path(out) / "settings.json")
    data = dict(marker["config"])
    base = default_config(data["task"]) if data.get("task") in ("box", "chess") else Config()
    config = merge(base, data)
    return marker["experiment"], Settings(
        config=config, out=Path(out), seed=marker["seed"], quick=marker["quick"], runs=marker["runs"]
    )


def _claim(s: Settings, name: str) -> Settings:
    """What produced the results in ``s.out``, as the marker its store
    writes with the first result; refuse to mix in results of other
    settings (resuming needs the same ones)."""
    marker = s.out / "settings.json"
    mine = {"experiment": name, "seed": s.seed, "quick": s.quick, "runs": s.runs, "config": _jsonable_config(s.config)}
    if marker.exists() and read_json(marker) != mine:
        raise ValueError(f"{s.out} holds results of other settings ({marker}); resume with the same ones or choose another --out")
    return replace(s, marker=(marker, mine))


def _jsonable_config(c: Config) -> dict:
    import json
    from dataclasses import asdict

    return json.loads(json.dumps(asdict(c), default=str))


def load_summary(out: str | os.PathLike[str]) -> dict:
    """Read an experiment's ``summary.json``."""
    return read_json(Path(out) / "summary.json")
