"""Demonstrations: time normalisation, velocities, training data, files and
the errors that name the demonstration, sample and joint."""

import numpy as np
import pytest
from problems import make_demos

from reachrl import Demonstrations


def test_demonstrations_normalise_and_differentiate():
    rng = np.random.default_rng(2)
    demos = make_demos(rng)
    T = demos.mean_duration
    N = demos.n_samples()
    norm = demos.normalized()
    assert norm.shape == (8, N, 3) and N == round(T / 0.02) + 1
    for d, traj in enumerate(demos.trajectories):
        np.testing.assert_allclose(norm[d, 0], traj[0])
        np.testing.assert_allclose(norm[d, -1], traj[-1])
    v = demos.velocities()
    np.testing.assert_allclose(v, np.gradient(norm, 0.02, axis=1))
    X = demos.training_data()
    assert X.shape == (8 * N, 4)
    np.testing.assert_allclose(X[:N, 0], np.arange(N) * 0.02)
    np.testing.assert_allclose(demos.mean_start(), np.mean([t[0] for t in demos.trajectories], axis=0))


def test_demonstration_files_round_trip(tmp_path):
    demos = make_demos(np.random.default_rng(3), n=3)
    for name in ["d.npz", "d.csv"]:
        demos.save(tmp_path / name)
        back = Demonstrations.load(tmp_path / name)
        assert back.dt == pytest.approx(demos.dt) and back.joint_names == demos.joint_names
        for a, b in zip(demos.trajectories, back.trajectories):
            np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="use .npz or .csv"):
        demos.save(tmp_path / "d.txt")
    with pytest.raises(FileNotFoundError):
        Demonstrations.load(tmp_path / "none.npz")


def test_bad_demonstrations_name_the_demonstration_and_sample():
    with pytest.raises(ValueError, match="demonstration 1 has a non-finite value at sample 2, joint 0"):
        Demonstrations([np.zeros((5, 2)), np.array([[0, 0], [1, 1], [np.nan, 0], [1, 1]])], dt=0.1)
    with pytest.raises(ValueError, match="ragged"):
        Demonstrations([[[0.0, 1.0], [1.0]]], dt=0.1)
    with pytest.raises(ValueError, match="demonstration 1 has 3 joints but demonstration 0 has 2"):
        Demonstrations([np.zeros((5, 2)), np.zeros((5, 3))], dt=0.1)
    with pytest.raises(ValueError, match="at least 2"):
        Demonstrations([np.zeros((1, 2))], dt=0.1)
    with pytest.raises(ValueError, match="dt"):
        Demonstrations([np.zeros((5, 2))], dt=0.0)
