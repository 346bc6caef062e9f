"""Robot-grade movements on a third-party arm: pybullet_data's Franka Panda
with its own meshes and fingers (examples/tasks/make_panda.py). The fingers
are tested, the learned movement keeps its limits from rest to rest, and
pybullet, replaying it under position control (`reachrl verify`), agrees."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from reachrl.cli import main
from reachrl.taskfile.load import load_task
from reachrl.taskfile.run import check_task
from reachrl.taskfile.verify import verify

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples" / "tasks"))
import make_panda  # noqa: E402


@pytest.fixture(scope="module")
def panda(tmp_path_factory):
    out = tmp_path_factory.mktemp("panda")
    make_panda.main([str(out)])
    return out


@pytest.fixture(scope="module")
def wall_result(panda, tmp_path_factory):
    out = tmp_path_factory.mktemp("learned") / "wall"
    assert (
        main(["learn", str(panda / "panda_wall.toml"), "--out", str(out), "--learners", "2", "--no-progress", "--no-figures"])
        == 0
    )
    return out


def test_the_demonstrations_hold_the_gripper_vertical(panda):
    setup = load_task(panda / "panda_wall.toml")
    robot = setup.task.robot
    for q in setup.demonstrations.trajectories:
        for row in q[:: max(1, len(q) // 10)]:
            _, quat = robot.hand_pose(row)
            assert 2 * np.arccos(min(1.0, abs(float(quat @ make_panda.DOWN)))) < 1e-4


def test_check_finds_the_fingers_blocked_by_the_low_wall(panda, capsys):
    setup = load_task(panda / "panda_wall.toml")
    rep = check_task(setup)
    assert rep.blocked_steps > 0 and rep.nearest_obstacle == "wall"
    assert rep.nearest_link in ("panda_leftfinger", "panda_rightfinger")
    # the unobstructed path: the hand passes over the wall, the open fingers through it
    task = setup.task
    free = task.ds.rollout(task.start, task.goal, task.modulation())
    wall = [o for o in task.scene.obstacles if o.name == "wall"]
    from reachrl import Scene

    d = task.robot.link_distances(free.positions, Scene(wall))[:, :, 0].min(axis=0)
    links = task.robot.collision_links
    assert d[links.index("panda_hand")] > 0 and d[links.index("panda_leftfinger")] == 0
    assert main(["check", str(panda / "panda_wall.toml")]) == 0
    out = capsys.readouterr().out
    assert "panda_leftfinger hangs off the chain: tested as carried by panda_hand (panda_finger_joint1 = 0.04)" in out
    assert "not tested: panda_link0 is fixed to the base and never moves (touches table there, exempt)" in out
    assert "nearest obstacle: wall, to panda_" in out and "finger" in out


def test_the_learned_movement_clears_the_fingers_in_pybullet_within_its_limits(panda, wall_result):
    rep = verify(wall_result)
    assert rep.ok, rep.to_dict()
    ours = json.loads((wall_result / "trajectory.json").read_text())
    theirs = {o["name"]: o for o in rep.obstacles}
    wall = next(c for c in ours["clearances"] if c["name"] == "wall")
    assert theirs["wall"]["distance_m"] > 0.005
    # pybullet's convex shapes carry a margin: distances agree to a few millimetres
    assert theirs["wall"]["distance_m"] == pytest.approx(wall["path"]["distance_m"], abs=3e-3)
    assert rep.tracking_error < 0.05
    assert ours["final_speed"] < 0.005 and ours["settle_blocked_steps"] == 0


def test_verify_reports_contacts_and_rows_beyond_the_limits(panda, wall_result, tmp_path, capsys):
    bad = tmp_path / "bad"
    shutil.copytree(wall_result, bad)
    setup = load_task(panda / "panda_wall.toml")
    task = setup.task
    free = task.ds.rollout(task.start, task.goal, task.modulation())  # through the wall, and twice as fast
    free.to_csv(bad / "trajectory.csv", setup.joint_names)
    table = np.loadtxt(bad / "trajectory.csv", delimiter=",", skiprows=1)
    s = len(setup.joint_names)
    table[:, 1 + s :] *= 3.0
    header = (bad / "trajectory.csv").read_text().split("\n", 1)[0]
    np.savetxt(bad / "trajectory.csv", table, delimiter=",", header=header, comments="")
    rep = verify(bad)
    wall = next(o for o in rep.obstacles if o["name"] == "wall")
    assert wall["contacts"] and any("finger" in link for c in wall["contacts"] for link in c["links"])
    assert any(v["what"] == "velocity" for v in rep.limit_violations)
    assert not rep.ok
    assert main(["verify", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "CONTACT at" in out and "beyond a limit" in out and "NOT OK" in out
