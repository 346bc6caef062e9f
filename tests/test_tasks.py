"""The shipped tasks obey the design rules of docs/design.md: a free goal for
every link, a blocked unlearned path, a feasible route, no start in collision."""

import numpy as np
import pytest

from reachrl import NACConfig, Scene, learn
from reachrl.paper import tasks
from reachrl.paper.config import default_config


@pytest.fixture(scope="module")
def box():
    return tasks.box_task()


@pytest.fixture(scope="module")
def chess():
    return tasks.chess_task()


def test_box_geometry_follows_the_spec(box):
    names = [o.name for o in box.scene.obstacles]
    assert names == ["table", "torso", "box", "plate"]
    plate = box.scene.obstacles[-1]
    # about (0.118, -0.212, -0.126), yaw about 37 deg, for the demonstrations of our first design
    assert np.linalg.norm(np.subtract(plate.center, [0.118, -0.212, -0.126])) < 0.015
    assert 20 < np.degrees(plate.rpy[2]) < 50
    np.testing.assert_allclose(box.robot.hand_position(box.goal), tasks.BOX_TARGET, atol=1e-5)
    np.testing.assert_allclose(box.robot.hand_position(box.start), tasks.BOX_START, atol=1e-5)


def test_goal_configurations_are_collision_free_for_every_link(box, chess):
    for task in (box, chess):
        assert not task.robot.in_collision(task.goal, task.scene)
        assert task.robot.distance(task.goal, task.scene) > 0.0
        assert not task.robot.hand_in_forbidden(task.goal, task.scene)


def test_unlearned_box_path_is_blocked_and_clears_without_the_plate(box):
    traj = box.rollout()
    assert traj.blocked.any() and traj.final_distance > 0.2
    free = box.ds.rollout(box.start, box.goal, box.modulation(), robot=box.robot, scene=Scene(box.scene.obstacles[:3]))
    assert not free.blocked.any() and free.final_distance < 0.05


def test_box_demonstrations_rise_and_come_down_into_the_box():
    demos = tasks.demonstrations(default_config("box"))
    arm = tasks.box_task().robot
    assert len(demos) == 26
    for traj in demos.trajectories:
        hand = arm.hand_position(traj)
        assert hand[:, 2].max() > hand[0, 2] + 0.05  # rises
        tail = hand[int(0.9 * len(hand)) :]
        assert np.all(np.diff(tail[:, 2]) <= 1e-9)  # comes down at the end
        assert np.ptp(tail[:, 0]) < 0.01 and np.ptp(tail[:, 1]) < 0.01  # from above
        assert np.abs(np.diff(traj, axis=0)).max() / demos.dt < 3.0  # smooth: no IK branch jumps


def test_chess_demonstrations_come_from_the_front_and_from_above():
    demos = tasks.demonstrations(default_config("chess"))
    arm = tasks.chess_task().robot
    heights = np.array([arm.hand_position(t)[:, 2].max() for t in demos.trajectories])
    assert np.sum(heights < tasks.WALL_TOP) == 13  # horizontal through the front opening
    assert np.sum(heights > tasks.WALL_TOP + 0.02) == 13  # over the walls
    inside = [arm.hand_in_forbidden(t, tasks.chess_scene()).any() for t in demos.trajectories]
    assert not any(inside)


def test_no_start_is_in_collision():
    for start in tasks.box_starts():
        t = tasks.box_task(start=start)
        assert not t.robot.in_collision(t.start, t.scene)
        np.testing.assert_allclose(t.robot.hand_position(t.start), start, atol=1e-5)
    for start in tasks.chess_starts():
        t = tasks.chess_task(start=start)
        assert not t.robot.in_collision(t.start, t.scene)
        np.testing.assert_allclose(t.robot.hand_position(t.start), start, atol=1e-5)


def test_sweep_start_lines():
    b = tasks.box_starts()
    assert b.shape == (23, 3) and b[0, 2] == pytest.approx(-0.195) and b[-1, 2] == pytest.approx(-0.085)
    c = tasks.chess_starts()
    assert c.shape == (23, 3) and c[0, 1] == pytest.approx(-0.010) and c[-1, 1] == pytest.approx(-0.250)


def test_chess_paths_from_the_side_enter_the_forbidden_volume_and_front_ones_do_not():
    right = tasks.chess_task(start=tasks.chess_starts()[-1])
    assert right.robot.hand_in_forbidden(right.rollout().positions, right.scene).any()
    front = tasks.chess_task()
    assert not front.robot.hand_in_forbidden(front.rollout().positions, front.scene).any()
    assert learn(front, default_config("chess").nac).trials == 1


def test_a_feasible_route_exists_and_goes_over_the_plate(box):
    res = learn(box, NACConfig(max_trials=2000), seed=0)
    assert res.success
    assert not box.robot.in_collision(res.ds_trajectory.positions, box.scene).any()
    plate = box.scene.obstacles[-1]
    hand = res.ds_hand
    near = np.linalg.norm(hand[:, :2] - np.asarray(plate.center)[:2], axis=1).argmin()
    assert hand[near, 2] > plate.center[2]  # passes above the plate's centre


def test_wrong_configs_for_a_task_are_refused():
    with pytest.raises(ValueError, match="box config"):
        tasks.box_task(config=default_config("chess"))
    with pytest.raises(ValueError, match="no collision-free configuration"):
        tasks.box_task(start=[0.19, -0.15, -0.195])  # inside the box
