"""The late-obstacle experiment (beyond the paper): obstacles that the
unlearned movement meets only in the last part of its time, where gamma
(eq 11, ``((T - t)/T)^2``) has handed the command to the attractor, so that
adapting the modulation can no longer steer the arm directly. The paper
names this its limit and learning gamma the remedy; this experiment looks
for the obstacles that expose it and measures whether the learned gamma
recovers them.

It has three stages, all on the box task without its plate:

1. a census: small obstacles of several shapes on a grid around the target
   box; a candidate is *late* when the start and the goal configuration are
   free, the unlearned dynamical-system path is first blocked at or after
   :data:`LATE_FRACTION` of the movement time, and the unlearned
   modulation-only path (what RL alone starts from) is blocked too, so
   that every learner has something to learn;
2. a screen: a few learners with fixed gamma on every late candidate, which
   ranks them by how hard fixed gamma finds them;
3. the comparison: the hardest candidate of each band of first contact
   (:data:`LATE_BANDS`) with ``runs`` learners in each of :data:`LATE_MODES`.

Success needs a path with no blocked step (``clearance = 0``) and the
reward costs every blocked step (``c4 = 10``): under the paper's success
test the arm would slide over a late obstacle to the goal at trial 1.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..._io import read_json, write_json
from ...learning.entry import learn_many
from ...learning.nac_config import NACConfig
from ...learning.task import Task
from ...world.scene import Box, Scene
from .. import tasks
from .framework import Job, Settings, figures, finish, run_jobs, settings_dict, statistics

#: A candidate is late when its first blocked step comes at or after this fraction of the movement time.
LATE_FRACTION = 0.6

#: The shapes the census places (name -> size in metres, axis-aligned).
LATE_SHAPES: dict[str, tuple[float, float, float]] = {
    "bar across": (0.01, 0.10, 0.01),
    "bar along": (0.10, 0.01, 0.01),
    "post": (0.01, 0.01, 0.10),
    "cube": (0.02, 0.02, 0.02),
    "tile": (0.04, 0.04, 0.01),
    "ceiling": (0.08, 0.08, 0.005),
    "wall across": (0.005, 0.08, 0.04),
    "wall along": (0.08, 0.005, 0.04),
}

#: The census grid of obstacle centres around the target box (metres): x, y, z ranges and steps.
LATE_GRID = ((0.10, 0.25, 0.01), (-0.22, -0.09, 0.01), (-0.17, -0.095, 0.005))

#: Success needs a clear path; the reward costs each blocked step.
LATE_SUCCESS = {"clearance": 0.0, "c4": 10.0}

#: The learners compared on each chosen obstacle (changes to the box task's NAC settings).
LATE_MODES: dict[str, dict[str, Any]] = {
    "fixed gamma, the paper's reward": {},
    "fixed gamma, DS term": {"ds_weight": 1.0},
    "learned gamma, DS term": {"ds_weight": 1.0, "learn_gamma": True},
    "RL alone": {"mode": "rl"},
}
#: The mode the screen ranks candidates by.
SCREEN_MODE = "fixed gamma, DS term"
SCREEN_RUNS = 4
SCREEN_BUDGET = 1500
LATE_BUDGET = 3000


@dataclass(frozen=True)
class LateCandidate:
    """An obstacle of the census that the unlearned path meets late."""

    shape: str
    obstacle: Box
    #: The time of the first blocked step as a fraction of the movement time.
    first_contact: float
    blocked_steps: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "shape": self.shape,
            "center": [float(c) for c in self.obstacle.center],
            "size": [float(c) for c in self.obstacle.size],
            "first_contact": self.first_contact,
            "blocked_steps": self.blocked_steps,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LateCandidate:
        box = Box(center=tuple(d["center"]), size=tuple(d["size"]), name=d["shape"])
        return cls(d["shape"], box, float(d["first_contact"]), int(d["blocked_steps"]))


def _axis(lo: float, hi: float, step: float) -> np.ndarray:
    return np.round(lo + step * np.arange(int(np.floor((hi - lo) / step + 1e-9)) + 1), 6)


def with_obstacle(base: Task, obstacle: Box) -> Task:
    """The box task ``base`` with ``obstacle`` in place of its plate.

    Returns
    -------
    Task
    """
    return replace(base, scene=Scene([tasks.TABLE, tasks.TORSO, tasks.BOX, obstacle]))


def census(base: Task, coarse: bool = False) -> tuple[list[LateCandidate], dict[str, dict[str, int]]]:
    """Place each of :data:`LATE_SHAPES` at every point of :data:`LATE_GRID`
    (every other point when ``coarse``) and keep the late ones.

    Returns
    -------
    (list of LateCandidate, dict)
        The late candidates, and per shape the counts of grid points that
        touch the start or goal configuration, leave the unlearned path
        free, block it before :data:`LATE_FRACTION`, block it late but leave
        the modulation-only path free, and are late.
    """
    axes = [_axis(lo, hi, step * (2 if coarse else 1)) for lo, hi, step in LATE_GRID]
    n = base.ds.n_samples
    late: list[LateCandidate] = []
    counts: dict[str, dict[str, int]] = {}
    for shape, size in LATE_SHAPES.items():
        c = {"points": 0, "start_or_goal_touches": 0, "path_free": 0, "blocked_early": 0, "modulation_free": 0, "late": 0}
        for x in axes[0]:
            for y in axes[1]:
                for z in axes[2]:
                    c["points"] += 1
                    box = Box(center=(float(x), float(y), float(z)), size=size, name=shape)
                    task = with_obstacle(base, box)
                    if task.in_collision(task.start) or task.in_collision(task.goal):
                        c["start_or_goal_touches"] += 1
                        continue
                    blocked = task.rollout().blocked
                    if not blocked.any():
                        c["path_free"] += 1
                        continue
                    first = float(np.argmax(blocked)) / (n - 1)
                    if first < LATE_FRACTION:
                        c["blocked_early"] += 1
                        continue
                    if not task.rollout(mode="modulation").blocked.any():
                        c["modulation_free"] += 1
                        continue
                    c["late"] += 1
                    late.append(LateCandidate(shape, box, first, int(blocked.sum())))
        counts[shape] = c
    return late, counts


def _late_config(s: Settings, mode: str, budget: int) -> NACConfig:
    return s.nac.replace(max_trials=min(s.nac.max_trials, budget), **LATE_SUCCESS, **LATE_MODES[mode])


def _tested(mode: str) -> str:
    """The rollout the success test checks: the modulation alone in rl mode."""
    return "modulation" if LATE_MODES[mode].get("mode") == "rl" else "ds"


def screen(s: Settings, base: Task, candidates: list[LateCandidate], runs: int) -> list[dict[str, Any]]:
    """``runs`` learners of :data:`SCREEN_MODE` on every candidate
    (:data:`SCREEN_BUDGET` trials): how many solve and in how many trials.

    Returns
    -------
    list of dict
        Per candidate: its description, ``solved`` and ``median_trials``.
    """
    cfg = _late_config(s, SCREEN_MODE, SCREEN_BUDGET)
    tasks_ = [with_obstacle(base, c.obstacle) for c in candidates for _ in range(runs)]
    learners = [100_000 + 10 * j + r for j in range(len(candidates)) for r in range(runs)]
    results = learn_many(
        tasks_, [cfg] * len(tasks_), seed=s.seed, learners=learners, progress=s.progress, description="late-obstacle screen"
    )
    rows = []
    for j, c in enumerate(candidates):
        group = results[j * runs : (j + 1) * runs]
        rows.append(
            {
                **c.to_dict(),
                "solved": sum(r.success for r in group),
                "runs": runs,
                "median_trials": float(np.median([r.trials for r in group])),
            }
        )
    return rows


#: The screen and the comparison group candidates by the time of their first contact (fractions of T).
LATE_BANDS = ((0.6, 0.7), (0.7, 0.8), (0.8, 0.9), (0.9, 1.0 + 1e-9))


def _band(row: dict[str, Any]) -> int | None:
    return next((b for b, (lo, hi) in enumerate(LATE_BANDS) if lo <= row["first_contact"] < hi), None)


def bands(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The screen per band of first contact: candidates, how many every
    screened learner solved and none did, and the median and largest of
    their median trials.

    Returns
    -------
    list of dict
    """
    out = []
    for b, (lo, hi) in enumerate(LATE_BANDS):
        group = [r for r in rows if _band(r) == b]
        med = [r["median_trials"] for r in group]
        out.append(
            {
                "from": lo,
                "to": min(hi, 1.0),
                "candidates": len(group),
                "all_solved": sum(r["solved"] == r["runs"] for r in group),
                "none_solved": sum(r["solved"] == 0 for r in group),
                "median_trials": float(np.median(med)) if med else None,
                "max_median_trials": float(max(med)) if med else None,
                "shapes": sorted({r["shape"] for r in group}),
            }
        )
    return out


def choose(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The hardest screened candidate for fixed gamma in each band of first
    contact that has one: fewest solved, then most median trials, then
    latest first contact.

    Returns
    -------
    list of dict
    """
    chosen = []
    for b in range(len(LATE_BANDS)):
        group = [r for r in rows if _band(r) == b]
        if group:
            chosen.append(min(group, key=lambda r: (r["solved"] / r["runs"], -r["median_trials"], -r["first_contact"])))
    return chosen


def label(row: dict[str, Any]) -> str:
    """A chosen obstacle's name in tables and figures.

    Returns
    -------
    str
    """
    x, y, z = (100 * v for v in row["center"])
    return f"{row['shape']} at ({x:.0f}, {y:.0f}, {z:.1f}) cm, contact at {100 * row['first_contact']:.0f} %"


def late_obstacle(s: Settings) -> dict[str, Any]:
    """The census, the screen and the comparison (see the module's text):
    ``runs`` learners in each of :data:`LATE_MODES` on the hardest late
    obstacle of each band of first contact (:data:`LATE_BUDGET` trials).

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    e = s.experiment
    t0 = time.perf_counter()
    base = tasks.box_task(config=s.config)
    late, counts = census(base, coarse=s.quick)
    if not late:
        raise ValueError(
            f"no late obstacle on this task: none of the {sum(c['points'] for c in counts.values())} placements "
            f"is first met after {100 * LATE_FRACTION:.0f} % of the movement with free start and goal"
        )
    # the screen is kept with the settings that made it: an interrupted run
    # resumes it only when nothing changed
    screen_file = s.out / "screen.json"
    made_by = json.loads(json.dumps(settings_dict(s)))  # as the file keeps it
    stored = read_json(screen_file) if screen_file.exists() else None
    if stored is not None and stored.get("settings") == made_by:
        rows = stored["rows"]
    else:
        rows = screen(s, base, late, min(SCREEN_RUNS, e.runs))
        write_json(screen_file, {"settings": made_by, "rows": rows})
    chosen = choose(rows)
    modes = list(LATE_MODES)
    jobs = [
        Job(
            f"o{k}_m{m}_{r:03d}",
            with_obstacle(base, LateCandidate.from_dict(row).obstacle),
            _late_config(s, mode, LATE_BUDGET),
            1000 * k + 100 * m + r,
        )
        for k, row in enumerate(chosen)
        for m, mode in enumerate(modes)
        for r in range(e.runs)
    ]
    recs = run_jobs(s, s.store(), jobs, "late-obstacle")
    groups: dict[str, dict[str, Any]] = {}
    per = len(modes) * e.runs
    for k, row in enumerate(chosen):
        groups[label(row)] = {}
        for m, mode in enumerate(modes):
            group = recs[k * per + m * e.runs : k * per + (m + 1) * e.runs]
            tested = _tested(mode)
            groups[label(row)][mode] = {
                **statistics(group, LATE_BUDGET),
                "touching": int(sum(bool(np.any(r[f"{tested}_blocked"])) for r in group)),
                "median_gamma_power": float(np.median([float(r["gamma_power"]) for r in group])),
                "median_clearance_mm": float(1000 * np.median([float(r[f"{tested}_clearance"]) for r in group])),
            }
    plots = figures()
    plots.late_obstacle_screen(rows, chosen, LATE_FRACTION, path=s.out / "late_obstacle_screen")
    plots.optimiser_bars(
        groups, title="late obstacles: fixed and learned gamma, RL alone (labels: runs solved)", path=s.out / "late_obstacle"
    )
    panels = []
    for k, row in enumerate(chosen):
        task = with_obstacle(base, LateCandidate.from_dict(row).obstacle)
        first = {}
        for m, mode in enumerate(modes):
            run = recs[k * per + m * e.runs]
            first[mode] = (run[f"{_tested(mode)}_hand"], run)
        panels.append((label(row), task, task.hand_path(task.rollout().positions), first))
    plots.late_obstacle_paths(panels, path=s.out / "late_obstacle_paths")
    summary = {
        "late_fraction": LATE_FRACTION,
        "census": counts,
        "late_candidates": len(late),
        "screen": {
            "mode": SCREEN_MODE,
            "runs": min(SCREEN_RUNS, e.runs),
            "budget": SCREEN_BUDGET,
            "all_solved": sum(r["solved"] == r["runs"] for r in rows),
            "none_solved": sum(r["solved"] == 0 for r in rows),
            "median_of_median_trials": float(np.median([r["median_trials"] for r in rows])) if rows else None,
            "bands": bands(rows),
        },
        "chosen": chosen,
        "modes": LATE_MODES,
        "success": LATE_SUCCESS,
        "groups": groups,
        "wall_time_s": time.perf_counter() - t0,
        "settings": settings_dict(s, budget=LATE_BUDGET),
    }
    arrays = {
        "trials": np.array([int(r["trials"]) for r in recs]),
        "screen_first_contact": np.array([r["first_contact"] for r in rows]),
        "screen_median_trials": np.array([r["median_trials"] for r in rows]),
        "screen_solved": np.array([r["solved"] for r in rows]),
    }
    return finish(s.out, "late-obstacle", summary, arrays)


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """For the view: each chosen obstacle with its first learned-gamma learner.

    Returns
    -------
    dict of label to (Task, result key)
    """
    base = tasks.box_task(config=s.config)
    chosen = read_json(s.out / "summary.json")["chosen"]
    m = list(LATE_MODES).index("learned gamma, DS term")
    return {
        label(row): (with_obstacle(base, LateCandidate.from_dict(row).obstacle), f"o{k}_m{m}_000") for k, row in enumerate(chosen)
    }
