"""A learner's typed result: everything the core knows crosses the language
boundary, and a saved result loads back bit for bit."""

import dataclasses

import numpy as np
import pytest

from reachrl import LearningResult, NACConfig, Trajectory, learn
from reachrl.learning.run_store import RunStore


@pytest.fixture(scope="module")
def result(blocked_reach):
    return learn(blocked_reach, NACConfig(max_trials=400), seed=3, learner=2)


def test_the_result_carries_the_cores_trajectories(result, blocked_reach):
    t = result.ds_trajectory
    n, s = blocked_reach.ds.n_samples, blocked_reach.ds.dof
    assert t.positions.shape == t.velocities.shape == (n, s) and t.blocked.shape == (n - 1,)
    # the core's velocities are its executed steps, not a difference rebuilt later
    np.testing.assert_allclose(t.velocities[1:], np.diff(t.positions, axis=0) / blocked_reach.ds.dt, atol=1e-9)
    assert result.ds_distance == pytest.approx(np.linalg.norm(t.positions[-1] - blocked_reach.goal), abs=1e-15)
    assert (result.seed, result.learner) == (3, 2)
    # the learner's rollouts reproduce: the final DS path is the task's rollout of the learned means
    again = blocked_reach.rollout(result.means)
    np.testing.assert_array_equal(again.positions, t.positions)
    np.testing.assert_array_equal(again.blocked, t.blocked)


def test_save_and_load_round_trip_every_field(result, tmp_path):
    path = result.save(tmp_path / "r.npz")
    back = LearningResult.load(path)
    for f in dataclasses.fields(LearningResult):
        a, b = getattr(back, f.name), getattr(result, f.name)
        if isinstance(b, Trajectory):
            for part in dataclasses.fields(Trajectory):
                np.testing.assert_array_equal(getattr(a, part.name), getattr(b, part.name), err_msg=f"{f.name}.{part.name}")
        elif isinstance(b, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
        else:
            assert a == b and type(a) is type(b), f.name
    # the experiments' store keeps the same file
    store = RunStore(tmp_path / "runs")
    store.save("one", result)
    assert LearningResult.load(store.path("one")).trials == result.trials


def test_a_file_of_another_format_is_refused(result, tmp_path):
    arrays = result.to_arrays()
    arrays["format_version"] = np.array(99)
    np.savez(tmp_path / "old.npz", **arrays)
    with pytest.raises(ValueError, match="format version 99"):
        LearningResult.load(tmp_path / "old.npz")


def test_a_trajectory_goes_to_csv_as_a_controller_takes_it(result, blocked_reach, tmp_path):
    traj = result.ds_trajectory
    names = blocked_reach.robot.joint_names
    path = traj.to_csv(tmp_path / "learned.csv", names)
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(["t", *names, *(f"{n}_velocity" for n in names)])
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table[:, 0], traj.times)
    np.testing.assert_array_equal(table[:, 1 : 1 + len(names)], traj.positions)  # repr round-trips floats exactly
    np.testing.assert_array_equal(table[:, 1 + len(names) :], traj.velocities)
    assert np.linalg.norm(table[-1, 1 : 1 + len(names)] - blocked_reach.goal) < 0.05  # it reaches the goal
    with pytest.raises(ValueError, match="distinct names"):
        traj.to_csv(tmp_path / "x.csv", ["a", "a", "b", "c"])
