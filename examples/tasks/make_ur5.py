"""Write a worked example on example-robot-data's UR5 (its URDF and meshes
as shipped; tip ``tool0``): eight demonstrations across a table with the
tool pointing down, and two task files:

- ``ur5.toml``: a post stands on the demonstrated path;
- ``ur5_low.toml``: the reach ends 2 cm above the table just beyond a low
  block, so the obstacle is met at the very end of the movement, where the
  paper's modulation has handed over to the attractor (its stated
  limitation).

The demonstrations follow minimum-jerk hand paths in position and
orientation (``Robot.ik_path``). Run::

    python examples/tasks/make_ur5.py OUT_FOLDER
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from make_panda import box, taught_reaches

#: The UR5's home posture with the tool pointing down, which settles the IK's branch.
HOME = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
START = np.array([0.45, -0.25, 0.25])
GOALS = {"ur5": np.array([0.45, 0.25, 0.25]), "ur5_low": np.array([0.45, 0.25, 0.02])}
DT, DEMOS = 0.02, 8

TASK = """\
# example-robot-data's UR5, its own URDF and meshes, reaches across a table
# with the tool pointing down{what}
# Written by examples/tasks/make_ur5.py.

[robot]
urdf = "{urdf}"
package_dirs = ["{share}"]
tip_link = "tool0"

[demonstrations]
file = "{name}_demos.csv"

[task]
name = "{name}"

[[scene.obstacles]]
type = "box"
name = "table"
center = [0.45, 0.0, -0.02]
size = [1.2, 1.4, 0.04]
{obstacle}
[learning]
learners = 8
max_trials = 3000
"""

BLOCK = box("block", (0.45, 0.17, 0.055), (0.06, 0.03, 0.11))
POST = box("post", (0.45, 0.0, 0.2), (0.06, 0.06, 0.4))


def share() -> Path:
    import cmeel

    return Path(cmeel.__file__).parent.parent / "cmeel.prefix" / "share"


def ur5_urdf() -> Path:
    return share() / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"


def demonstrations(goal: np.ndarray, seed: int = 0) -> list[np.ndarray]:
    from reachrl import Robot

    arm = Robot.from_urdf(ur5_urdf(), tip_link="tool0", package_dirs=[share()])
    down = arm.hand_pose(HOME)[1]
    rng = np.random.default_rng(seed)
    # the goals end at most 5 mm higher, never lower: the low one is 2 cm above the table
    return taught_reaches(arm, START, goal, HOME, down, rng, lambda r: np.r_[r.uniform(-0.01, 0.01, 2), r.uniform(0.0, 0.005)])


def main(argv: Sequence[str] | None = None) -> int:
    from reachrl import Demonstrations, Robot

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="the folder the task files and demonstrations go to")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = Robot.from_urdf(ur5_urdf(), tip_link="tool0", package_dirs=[share()]).joint_names
    for name, what, obstacle in (
        ("ur5", ",\n# but a post now stands on the demonstrated path.", POST),
        ("ur5_low", ", down to 2 cm above it just beyond a low block:\n# the obstacle is met at the end of the movement.", BLOCK),
    ):
        Demonstrations(demonstrations(GOALS[name]), DT, names).save(out / f"{name}_demos.csv")
        text = TASK.format(what=what, urdf=ur5_urdf(), share=share(), name=name, obstacle=obstacle)
        (out / f"{name}.toml").write_text(text)
        print(f"wrote {out / f'{name}.toml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
