"""Learning results that refactors and speed-ups must keep bit for bit.

The golden learners start from stored inputs, never from a fit made at test
time: ``tests/data/golden_tasks.npz`` holds each task's GMR tables, start,
goal, dynamical-system constants and scene exactly as floats, so the core
sees the same numbers on every machine. (The fit itself runs scikit-learn's
EM on the CPU's BLAS kernels, which round differently on AVX2 and AVX-512;
docs/design.md, "Reproducibility", has the contract and the measured sizes.)

``python tests/golden.py`` writes ``tests/data/golden_learning.json`` from the
current build and the stored tasks; ``python tests/golden.py --tasks`` first
refits the tasks on this machine and stores them (do that only when the
paper's tasks themselves change). ``tests/test_bit_identity.py`` recomputes
every record and compares, so a change that moves one collision verdict or
reorders one floating-point operation in the dynamics or the learner fails.
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np

import reachrl
from reachrl.imitation.gmr import ModulationBasis
from reachrl.paper import tasks

DATA = Path(__file__).parent / "data"
GOLDEN = DATA / "golden_learning.json"
TASKS = DATA / "golden_tasks.npz"
_BASIS = [f.name for f in fields(ModulationBasis)]
_DS = ("alpha", "beta", "dt", "duration", "gamma_power")


def digest(a: np.ndarray) -> str:
    """SHA-256 of an array's float64 bytes: equal only when bit-identical."""
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()[:24]


def fitted_tasks() -> dict[str, reachrl.Task]:
    """The golden learners' tasks as the pipeline builds them on this
    machine (demonstrations, EM, GMR, IK)."""
    return {
        "box": tasks.box_task(),
        "box lowest start": tasks.box_task(tasks.box_starts()[0]),
        "chess right start": tasks.chess_task(tasks.chess_starts()[20]),
    }


def _shapes(prefix: str, shapes: tuple) -> dict[str, np.ndarray]:
    for s in shapes:
        if not isinstance(s, reachrl.Box):
            raise TypeError(f"the golden tasks store boxes only, got {type(s).__name__}")
    return {
        f"{prefix}/names": np.array([s.name for s in shapes], dtype=str),
        f"{prefix}/boxes": np.array([[*s.center, *s.size, *s.rpy] for s in shapes], dtype=np.float64).reshape(-1, 9),
    }


def save_tasks(named: dict[str, reachrl.Task], path: Path = TASKS) -> None:
    """Store every float a task hands the core, exactly."""
    out: dict[str, np.ndarray] = {}
    for name, task in named.items():
        for f in _BASIS:
            out[f"{name}/basis/{f}"] = np.asarray(getattr(task.basis, f))
        out[f"{name}/start"], out[f"{name}/goal"] = task.start, task.goal
        out[f"{name}/ds"] = np.array([getattr(task.ds, k) for k in _DS])
        out[f"{name}/joint_limits"] = task.ds.joint_limits
        out[f"{name}/kind"] = np.array([task.reward, task.name, task.ds.contact])
        out |= _shapes(f"{name}/obstacles", task.scene.obstacles) | _shapes(f"{name}/forbidden", task.scene.forbidden)
    np.savez_compressed(path, **out)


def _boxes(data: np.lib.npyio.NpzFile, prefix: str) -> list[reachrl.Box]:
    rows, names = data[f"{prefix}/boxes"], data[f"{prefix}/names"]
    return [reachrl.Box(r[0:3], r[3:6], r[6:9], name=str(n)) for r, n in zip(rows, names, strict=True)]


def stored_tasks(path: Path = TASKS) -> dict[str, reachrl.Task]:
    """The golden tasks from their stored floats, on the HOAP-3 (the robot is
    built by the core from its own constants, the same on every machine)."""
    robot = reachrl.Robot.hoap3()
    out = {}
    with np.load(path) as data:
        for name in sorted({k.split("/")[0] for k in data.files}):
            reward, label, contact = (str(v) for v in data[f"{name}/kind"])
            ds = reachrl.DynamicalSystem(
                **dict(zip(_DS, map(float, data[f"{name}/ds"]), strict=True)),
                joint_limits=data[f"{name}/joint_limits"],
                contact=contact,
            )
            basis = ModulationBasis(*(data[f"{name}/basis/{f}"] for f in _BASIS))
            scene = reachrl.Scene(_boxes(data, f"{name}/obstacles"), _boxes(data, f"{name}/forbidden"))
            out[name] = reachrl.Task(basis, data[f"{name}/start"], data[f"{name}/goal"], ds, robot, scene, reward, label)
    return out


def cases(named: dict[str, reachrl.Task] | None = None) -> list[tuple[str, reachrl.Task, reachrl.NACConfig, int, int]]:
    """(name, task, config, seed, learner) of every recorded learner, on the
    stored tasks unless ``named`` gives others."""
    t = stored_tasks() if named is None else named
    box, low, chess_right = t["box"], t["box lowest start"], t["chess right start"]
    # the paper's exploration, success and reward, as the paper's tasks set them
    base = reachrl.NACConfig(sigma_min=0.0, clearance=None, c4=0.0)
    out = []
    for i in range(4):
        out.append((f"box ds+rl learner {i}", box, base, 0, i))
    for i in range(2):
        out.append((f"box rl learner {i}", box, base.replace(mode="rl", max_trials=1500), 0, i))
    # the paper's reward with the convergence stop (the default before the DS term)
    out.append(("box convergence", box, base.replace(stop="convergence", max_trials=1200, ds_weight=0.0), 7, 0))
    out.append(("box step exploration", box, base.replace(exploration="step", max_trials=400), 1, 0))
    out.append(("box plain step", box, base.replace(step="plain", alpha_learn=0.05, max_trials=400), 1, 0))
    out.append(("box joint critic", box, base.replace(critic="joint", max_trials=800), 2, 0))
    out.append(("box lowest start rl", low, base.replace(mode="rl", max_trials=1500), 0, 3))
    for i in range(2):
        out.append((f"chess right start learner {i}", chess_right, base, 0, i))
    return out


def record(result: reachrl.LearningResult) -> dict:
    return {
        "success": bool(result.success),
        "trials": int(result.trials),
        "updates": int(result.updates),
        "means": digest(result.means),
        "rewards": digest(result.rewards),
        "ds_positions": digest(result.ds_trajectory.positions),
        "modulation_positions": digest(result.modulation_trajectory.positions),
    }


def compute(named: dict[str, reachrl.Task] | None = None) -> dict[str, dict]:
    return {name: record(reachrl.learn(task, cfg, seed=seed, learner=learner)) for name, task, cfg, seed, learner in cases(named)}


if __name__ == "__main__":
    if "--tasks" in sys.argv[1:]:
        save_tasks(fitted_tasks())
    data = compute()
    GOLDEN.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    json.dump({k: (v["trials"], v["success"]) for k, v in data.items()}, sys.stdout, indent=1)
