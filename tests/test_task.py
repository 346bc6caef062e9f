"""A task is a value: it cannot be changed under a learner, it copies the
arrays it is given, it converts them at the boundary, and every entry point
refuses a start in collision."""

import dataclasses

import numpy as np
import pytest

from reachrl import Box, ModulationBasis, NACConfig, Scene, Task, learn


def test_a_task_cannot_be_changed_after_it_is_made(blocked_reach):
    with pytest.raises(dataclasses.FrozenInstanceError):
        blocked_reach.scene = Scene()
    with pytest.raises(ValueError, match="read-only"):
        blocked_reach.goal[0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        blocked_reach.basis.mu[0, 0] = 1.0


def test_a_task_keeps_copies_of_the_callers_arrays(blocked_reach):
    t = blocked_reach
    start = np.array(t.start)
    task = Task(t.basis, start, t.goal, t.ds, t.robot, t.scene)
    start[:] = 0.0
    np.testing.assert_array_equal(task.start, t.start)


def test_a_changed_problem_is_a_new_task_and_is_solved_as_shown(blocked_reach):
    cfg = NACConfig(max_trials=300)
    before = learn(blocked_reach, cfg, seed=0)
    free = dataclasses.replace(blocked_reach, scene=Scene(), goal=blocked_reach.start)
    after = learn(free, cfg, seed=0)
    # the new task is solved as its fields say: the goal is the start, nothing blocks
    assert after.success and after.trials == 1
    assert after.ds_trajectory.final_distance < cfg.success_distance
    np.testing.assert_array_equal(after.ds_trajectory.goal, blocked_reach.start)
    # and a result never contradicts its own success flag
    for r in (before, after):
        assert r.success == (r.ds_trajectory.final_distance < cfg.success_distance)


def test_float32_tables_are_converted_at_the_boundary(blocked_reach):
    t = blocked_reach
    b = t.basis
    b32 = ModulationBasis(*(np.asarray(getattr(b, f.name), dtype=np.float32) for f in dataclasses.fields(b)))
    task = Task(b32, t.start.astype(np.float32), t.goal, t.ds, t.robot, t.scene)
    assert task.basis.h.dtype == np.float64
    res = learn(task, NACConfig(max_trials=50), seed=1)
    assert res.trials >= 1 and res.means.dtype == np.float64


def test_every_entry_point_refuses_a_start_in_collision(blocked_reach):
    t = blocked_reach
    pea = Box(t.robot.hand_position(t.start), [0.01] * 3, name="pea")
    scene = Scene([pea])
    message = r'start configuration is in collision: "\w+" touches "pea"'
    with pytest.raises(ValueError, match=message):
        t.ds.rollout(t.start, t.goal, t.basis.modulation(), robot=t.robot, scene=scene)
    with pytest.raises(ValueError, match="rollout 1: the " + message):
        t.ds.rollout_many(np.stack([t.goal, t.start]), t.goal, t.basis.modulation(), robot=t.robot, scene=scene)
    task = Task(t.basis, t.start, t.goal, t.ds, t.robot, scene)
    with pytest.raises(ValueError, match=message):
        task.rollout()
    with pytest.raises(ValueError, match=message):
        learn(task)
