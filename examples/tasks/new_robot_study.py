"""Do the default settings learn on robots they were not tuned on?

Two seven-joint arms with mesh collision geometry, each reaching past an
obstacle on its demonstrated path, 8 learners each, with the defaults
(exploration floor 0.1 rad/s, success only for paths that never touch) and
with the paper's exploration (the demonstrations' spread alone,
``sigma_min = 0``):

- ``arm7``: the worked example, ``examples/tasks/arm7.toml``.
- ``iiwa``: pybullet_data's KUKA iiwa (``kuka_iiwa/model.urdf``, its own STL
  meshes), ten consistent demonstrations of a straight 60 cm reach (5 mm
  spread), a 6 x 2 x 6 cm plate across the hand's unlearned path.

Run from the repository root (needs ``pip install pybullet``)::

    python examples/tasks/new_robot_study.py

It prints a markdown table and writes ``docs/results/new_robot.json``.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

import reachrl
from reachrl._io import write_json
from reachrl.paper.tasks import hand_path

ROOT = Path(__file__).resolve().parents[2]
#: The iiwa's posture toward which IK resolves the redundancy: elbow up, hand down.
IIWA_REST = np.array([0.0, 0.6, 0.0, -1.3, 0.0, 1.0, 0.0])


def iiwa_task(demonstrations: int = 10, seed: int = 0) -> reachrl.Task:
    """pybullet_data's iiwa reaching 60 cm sideways past a plate."""
    import pybullet_data

    arm = reachrl.Robot.from_urdf(os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf"))
    start, goal = np.array([0.55, -0.3, 0.35]), np.array([0.55, 0.3, 0.35])
    first = arm.ik_posture(start, IIWA_REST, IIWA_REST, max_iterations=3000)
    rng = np.random.default_rng(seed)
    demos = []
    for _ in range(demonstrations):
        n = int(round(rng.uniform(1.8, 2.2) / 0.02)) + 1
        a, b = start + rng.normal(scale=0.005, size=3), goal + rng.normal(scale=0.005, size=3)
        q, rows = first.q, []
        for p in hand_path(a, b, lift=rng.uniform(0.0, 0.005), peak=0.5, n=n):
            q = arm.ik_posture(p, q, IIWA_REST, max_iterations=200).q
            rows.append(q)
        demos.append(np.array(rows))
    d = reachrl.Demonstrations(demos, 0.02, arm.joint_names)
    ds = reachrl.DynamicalSystem(robot=arm, dt=d.dt, duration=d.mean_duration)
    basis = reachrl.GMR(5).fit(d).modulation_basis(ds.times)
    free = ds.rollout(d.mean_start(), d.mean_goal(), basis.modulation())
    hand = arm.hand_position(free.positions)
    plate = reachrl.Box(center=hand[np.argmin(abs(hand[:, 1]))], size=(0.06, 0.02, 0.06), name="plate")
    return reachrl.Task(basis, d.mean_start(), d.mean_goal(), ds, arm, reachrl.Scene([plate]), name="iiwa")


def main() -> int:
    arm7 = reachrl.load_task(ROOT / "examples" / "tasks" / "arm7.toml").task
    rows = {}
    for task in (arm7, iiwa_task()):
        for label, config in (
            ("defaults", reachrl.NACConfig(max_trials=3000)),
            ("sigma_min = 0", reachrl.NACConfig(max_trials=3000, sigma_min=0.0)),
        ):
            t0 = time.perf_counter()
            results = reachrl.learn_many(task, config, runs=8, seed=0, progress=False)
            trials = [r.trials for r in results]
            rows[f"{task.name}, {label}"] = {
                "solved": sum(r.success for r in results),
                "runs": len(results),
                "median_trials": float(np.median(trials)),
                "trials": trials,
                "touching": sum(bool(r.ds_trajectory.blocked.any()) for r in results),
                "median_clearance_mm": float(1000 * np.median([r.ds_clearance for r in results])),
                "wall_time_s": time.perf_counter() - t0,
            }
    write_json(ROOT / "docs" / "results" / "new_robot.json", rows)
    print("| task, exploration | solved | median trials | learned paths touching | median clearance |")
    print("|---|---|---|---|---|")
    for name, r in rows.items():
        print(
            f"| {name} | {r['solved']}/{r['runs']} | {r['median_trials']:.0f} | {r['touching']}/{r['runs']} "
            f"| {r['median_clearance_mm']:.1f} mm |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
