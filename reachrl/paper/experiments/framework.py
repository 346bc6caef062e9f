"""What every experiment of the paper (section 3) is made of: its
learners as jobs, the store they are saved in, the command line's settings,
the statistics of a group of learners and the end of an experiment.

Every learner's result is written to its own file under ``OUT/runs/`` as it
finishes (atomically), so an interrupted experiment resumes where it stopped:
run it again with the same arguments and only the missing learners run. Each
learner's random streams come from ``(seed, learner index)`` with a fixed
index per (point, run), so results do not depend on threads or resumption.
An experiment ends by writing ``summary.json`` (the figures of merit),
``data.npz`` (per-learner arrays) and its figures (PNG and PDF).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from ..._io import write_json, write_npz
from ...learning.entry import learn_many
from ...learning.nac_config import NACConfig
from ...learning.run_store import Record, RunStore
from ...learning.task import Task
from ..config import Config, ExperimentConfig


def figures() -> ModuleType:
    """The figures module, imported when the first figure is drawn:
    matplotlib costs about half a second, which ``reachrl --help`` must not pay."""
    from ...views import paper_figures as plots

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
    job's result, as stored, in order."""
    # each stored result is read once: whole, it is returned as read
    stored = {j.key: r for j in jobs if (r := store.read(j.key)) is not None}
    pending_all = [j for j in jobs if j.key not in stored]
    # what this run learns is kept as it was saved, not read back
    ran: dict[str, Record] = {}
    # one batch per learner kind (the black-box methods run outside the NAC's batch)
    for kind in dict.fromkeys((j.method, j.settings) for j in pending_all):
        pending = [j for j in pending_all if (j.method, j.settings) == kind]
        results = learn_many(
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
        ran.update((j.key, RunStore.record(r)) for j, r in zip(pending, results, strict=True))
    return [ran[j.key] if j.key in ran else stored[j.key] for j in jobs]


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


def statistics(records: Sequence[Record], max_trials: int) -> dict[str, Any]:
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


def finish(out: Path, name: str, summary: dict[str, Any], arrays: dict[str, Any]) -> dict[str, Any]:
    summary = {"experiment": name, **summary}
    from ...views import drawing

    drawing.close_all()  # the figures are saved; an experiment opens dozens
    write_npz(out / "data.npz", **arrays)
    write_json(out / "summary.json", summary)
    return summary


def settings_dict(s: Settings, **extra: Any) -> dict[str, Any]:
    return {"seed": s.seed, "quick": s.quick, "nac": s.nac.to_dict(), "experiment": vars(s.experiment), **extra}


def sweep(
    s: Settings, name: str, make_task: Callable[[np.ndarray], Task], starts: np.ndarray, runs: int, cfg: NACConfig
) -> tuple[list[list[Record]], list[Task]]:
    task_list = [make_task(st) for st in starts]
    jobs = [Job(f"start{i + 1:02d}_{r:03d}", t, cfg, i * 1000 + r) for i, t in enumerate(task_list) for r in range(runs)]
    recs = run_jobs(s, s.store(), jobs, name)
    return [recs[i * runs : (i + 1) * runs] for i in range(len(starts))], task_list


def selected_starts(n: int) -> list[int]:
    return [i for i in SELECTED_STARTS if i <= n] if n >= 21 else sorted({1, (n + 1) // 2, n})
