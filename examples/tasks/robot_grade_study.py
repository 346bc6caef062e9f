"""Are learned movements ones a robot can run? The robot-grade defaults of
task files (success at the hand within 5 mm, judged on the movement brought
to rest; the URDF's velocity limits and an acceleration limit of 3x the
demonstrations' peak inside the rollout; the exported movement brought to
rest) beside the paper's system (joint-space success at T, no motion
limits), on five tasks with 8 learners each:

- ``arm7``: the worked example, ``examples/tasks/arm7.toml``;
- ``panda``, ``panda_wall``: pybullet_data's Franka Panda with its meshes
  and fingers, a post on the path, or a low wall the open fingers would cut
  (``examples/tasks/make_panda.py``);
- ``ur5``, ``ur5_low``: example-robot-data's UR5, a post on the path, or a
  goal 2 cm above the table just beyond a low block
  (``examples/tasks/make_ur5.py``).

For every successful learner's movement (as exported: settled for the
robot-grade defaults) it measures the largest velocity over the URDF limit, the largest
acceleration over the acceleration limit, the speed of the first step and
of the last row, and the hand's final distance; the best learner of each
robot-grade task is replayed in pybullet (``reachrl verify``). Run from the
repository root (needs ``pip install 'reachrl[sim]' example-robot-data``)::

    python examples/tasks/robot_grade_study.py

It prints a markdown table and writes ``docs/results/robot_grade.json``.
"""

from __future__ import annotations

import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))


def task_files(folder: Path) -> dict[str, Path]:
    import make_panda
    import make_ur5

    make_panda.main([str(folder)])
    make_ur5.main([str(folder)])
    return {
        "arm7": HERE / "arm7.toml",
        "panda": folder / "panda.toml",
        "panda_wall": folder / "panda_wall.toml",
        "ur5": folder / "ur5.toml",
        "ur5_low": folder / "ur5_low.toml",
    }


def paper_system(setup):  # type: ignore[no-untyped-def]
    """The same task with the paper's system: no motion limits, success in joint space at T."""
    from reachrl import DynamicalSystem

    ds = setup.task.ds
    plain = DynamicalSystem(ds.alpha, ds.beta, ds.dt, ds.duration, ds.joint_limits, ds.contact, gamma_power=ds.gamma_power)
    return replace(setup, task=replace(setup.task, ds=plain), config=replace(setup.config, hand_tolerance=None, settle=False))


def measure(setup, folder: Path, settle: bool, acceleration_limit: np.ndarray) -> dict:  # type: ignore[no-untyped-def]
    from reachrl import LearningResult
    from reachrl.taskfile.run import learn_task

    summary = learn_task(setup, folder, progress=False, figures=False)
    robot, task = setup.task.robot, setup.task
    rows = []
    for i in range(setup.learners):
        r = LearningResult.load(folder / "runs" / f"learner_{i:04d}.npz")
        traj = task.ds.settle(r.ds_trajectory, robot=robot, scene=task.scene) if settle else r.ds_trajectory
        v = traj.velocities
        a = np.gradient(v, task.ds.dt, axis=0)  # as reachrl export computes them
        rows.append(
            {
                "success": bool(r.success),
                "trials": int(r.trials),
                "velocity_over_limit": float((np.abs(v) / robot.velocity_limits).max()),
                "acceleration_over_limit": float((np.abs(a) / acceleration_limit).max()),
                "first_step_speed": float(np.abs(v[1]).max()),
                "final_speed": float(np.abs(v[-1]).max()),
                "hand_distance_m": float(
                    np.linalg.norm(robot.hand_position(traj.positions[-1]) - robot.hand_position(task.goal))
                ),
            }
        )
    return {
        "solved": int(summary["solved"]),
        "learners": int(summary["learners"]),
        "median_trials": float(summary["median_trials"]),
        "learners_detail": rows,
    }


def main() -> int:
    from reachrl._io import write_json
    from reachrl.taskfile.load import load_task
    from reachrl.taskfile.verify import verify

    results: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        files = task_files(Path(tmp) / "tasks")
        for name, path in files.items():
            setup = load_task(path)
            bound = setup.task.ds.acceleration_limits
            for variant, s, settle in (("paper system", paper_system(setup), False), ("robot-grade", setup, True)):
                out = Path(tmp) / f"{name}-{variant.replace(' ', '_')}"
                row = measure(s, out, settle, bound)
                if variant == "robot-grade":
                    rep = verify(out, setup)
                    row["pybullet"] = {
                        "ok": rep.ok,
                        "contacts": rep.contacts,
                        "rows_beyond_limits": len(rep.limit_violations),
                        "tracking_error": rep.tracking_error,
                        "closest_m": {o["name"]: o["distance_m"] for o in rep.obstacles},
                    }
                results[f"{name}, {variant}"] = row
                print(f"{name}, {variant}: {row['solved']}/{row['learners']}, median {row['median_trials']:g}", flush=True)
    print()
    columns = ["solved", "median trials", "max v / v_limit", "max a / a_limit", "first step", "final speed", "hand at the end"]
    print("| task, system | " + " | ".join(columns) + " | pybullet |")
    print("|---|---|---|---|---|---|---|---|---|")
    for key, row in results.items():
        d = [x for x in row["learners_detail"] if x["success"]]  # what would go to the robot
        pb = row.get("pybullet")
        verdict = (
            ""
            if pb is None
            else (
                "no contact, within limits" if pb["ok"] else f"{pb['contacts']} contacts, {pb['rows_beyond_limits']} rows beyond"
            )
        )
        print(
            f"| {key} | {row['solved']}/{row['learners']} | {row['median_trials']:g} | "
            f"{max(x['velocity_over_limit'] for x in d):.2f} | {max(x['acceleration_over_limit'] for x in d):.1f} | "
            f"{max(x['first_step_speed'] for x in d):.2f} rad/s | {max(x['final_speed'] for x in d):.3f} rad/s | "
            f"{1000 * max(x['hand_distance_m'] for x in d):.1f} mm | {verdict} |"
        )
    write_json(ROOT / "docs" / "results" / "robot_grade.json", results, strict=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
