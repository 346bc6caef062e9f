"""Learning results that refactors and speed-ups must keep bit for bit.

``python tests/golden.py`` writes ``tests/data/golden_learning.json`` from the
current build; ``tests/test_bit_identity.py`` recomputes every record and
compares. The file was written before the core was reorganised, so a change
that moves one collision verdict or reorders one floating-point operation in
the dynamics or the learner fails that test.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

import reachrl
from reachrl import tasks

GOLDEN = Path(__file__).parent / "data" / "golden_learning.json"


def digest(a: np.ndarray) -> str:
    """SHA-256 of an array's float64 bytes: equal only when bit-identical."""
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()[:24]


def cases() -> list[tuple[str, reachrl.Task, reachrl.NACConfig, int, int]]:
    """(name, task, config, seed, learner) of every recorded learner."""
    box = tasks.box_task()
    chess_right = tasks.chess_task(tasks.chess_starts()[20])
    low = tasks.box_task(tasks.box_starts()[0])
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


def compute() -> dict[str, dict]:
    return {name: record(reachrl.learn(task, cfg, seed=seed, learner=learner)) for name, task, cfg, seed, learner in cases()}


if __name__ == "__main__":
    data = compute()
    GOLDEN.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    json.dump({k: (v["trials"], v["success"]) for k, v in data.items()}, sys.stdout, indent=1)
