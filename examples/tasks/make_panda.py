"""Write a worked example on a third-party arm with its own meshes: the
Franka Panda of pybullet_data (its URDF and meshes as shipped, the fingers
on their own joints), eight demonstrations of a reach across a table with
the gripper pointing down, and two task files:

- ``panda.toml``: a post stands on the demonstrated path;
- ``panda_wall.toml``: a low wall the hand passes over but the open fingers,
  hanging 5 cm below the hand, do not.

The demonstrations are minimum-jerk hand paths with their own small start,
goal and lift, followed in position and orientation (the gripper vertical)
by ``Robot.ik_path``. pybullet_data is installed with ``reachrl[sim]``, so
the task files name its URDF by absolute path. Run::

    python examples/tasks/make_panda.py OUT_FOLDER

then ``reachrl check``, ``learn``, ``verify`` and ``export`` on the task files.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: The gripper's opening (each finger, m) and the hand's orientation: the z axis down.
FINGER, DOWN = 0.04, (1.0, 0.0, 0.0, 0.0)
#: The Panda's "ready" posture, which settles the seventh joint's freedom.
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
START, GOAL = np.array([0.45, -0.30, 0.30]), np.array([0.45, 0.30, 0.30])
DT, DEMOS = 0.02, 8

TASK = """\
# pybullet_data's Franka Panda, its own URDF and meshes, reaches across a
# table with the gripper pointing down{what}
# Written by examples/tasks/make_panda.py.

[robot]
urdf = "{urdf}"
tip_link = "panda_grasptarget"               # between the fingertips
fixed_joints = {{ panda_finger_joint1 = {finger} }}  # open; finger 2 mimics it

[demonstrations]
file = "panda_demos.csv"

[task]
name = "{name}"

[[scene.obstacles]]
type = "box"
name = "table"
center = [0.5, 0.0, -0.02]
size = [1.0, 1.4, 0.04]
{obstacle}
[learning]
learners = 8
max_trials = 3000
"""


def box(name: str, center: Sequence[float], size: Sequence[float]) -> str:
    """A box obstacle's ``[[scene.obstacles]]`` table."""

    def fmt(v: Sequence[float]) -> str:
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    return f'\n[[scene.obstacles]]\ntype = "box"\nname = "{name}"\ncenter = {fmt(center)}\nsize = {fmt(size)}\n'


POST = box("post", (0.45, 0.0, 0.2), (0.06, 0.06, 0.4))
WALL = box("wall", (0.45, 0.0, 0.17), (0.6, 0.04, 0.34))


def panda_urdf() -> Path:
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"


def hand_path(a: np.ndarray, b: np.ndarray, lift: float, n: int) -> np.ndarray:
    """A minimum-jerk straight line from ``a`` to ``b`` raised by ``lift`` at its middle."""
    s = np.linspace(0.0, 1.0, n)
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    path = a + np.outer(blend, b - a)
    path[:, 2] += lift * np.sin(np.pi * blend)
    return path


def taught_reaches(
    arm: Any,
    start: np.ndarray,
    goal: np.ndarray,
    home: np.ndarray,
    orientation: np.ndarray,
    rng: np.random.Generator,
    goal_jitter: Callable[[np.random.Generator], np.ndarray],
) -> list[np.ndarray]:
    """DEMOS reaches of the hand as a teacher varies them: from within 1 cm
    of ``start`` to ``goal`` plus ``goal_jitter(rng)``, each 1.8-2.2 s with a
    lift of 1-3 cm, the hand held at ``orientation``, solved by IK from
    ``home`` and pulled toward it (one branch of the arm)."""
    demos = []
    for _ in range(DEMOS):
        a = start + rng.uniform(-0.01, 0.01, 3)
        b = goal + goal_jitter(rng)
        n = int(round(rng.uniform(1.8, 2.2) / DT)) + 1
        path = hand_path(a, b, rng.uniform(0.01, 0.03), n)
        demos.append(arm.ik_path(path, np.tile(orientation, (n, 1)), q0=home, rest=home))
    return demos


def demonstrations(seed: int = 0) -> list[np.ndarray]:
    from reachrl import Robot

    arm = Robot.from_urdf(panda_urdf(), tip_link="panda_grasptarget", fixed_joints={"panda_finger_joint1": FINGER})
    rng = np.random.default_rng(seed)
    return taught_reaches(arm, START, GOAL, READY, DOWN, rng, lambda r: r.uniform(-0.01, 0.01, 3))


def main(argv: Sequence[str] | None = None) -> int:
    from reachrl import Demonstrations, Robot

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="the folder the task files and demonstrations go to")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    arm = Robot.from_urdf(panda_urdf(), tip_link="panda_grasptarget")
    Demonstrations(demonstrations(), DT, arm.joint_names).save(out / "panda_demos.csv")
    for name, what, obstacle in (
        ("panda", ",\n# but a post now stands on the demonstrated path.", POST),
        ("panda_wall", ", over a low wall\n# that the open fingers, 5 cm below the hand, would cut through.", WALL),
    ):
        text = TASK.format(what=what, urdf=panda_urdf(), finger=FINGER, name=name, obstacle=obstacle)
        (out / f"{name}.toml").write_text(text)
        print(f"wrote {out / f'{name}.toml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
