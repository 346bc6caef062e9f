"""Beyond the paper: a reward term for the dynamical-system path, so that the
convergence stop keeps the reproduction, and the DS test recorded at every
evaluation of the means."""

import numpy as np
import pytest

import reachrl
from reachrl import NACConfig, learn


def test_the_ds_term_costs_w_c2_times_the_ds_distance_of_the_command(blocked_reach):
    t = blocked_reach
    K, s = t.basis.mu.shape
    paper, weighted = NACConfig(ds_weight=0.0), NACConfig(ds_weight=2.0)
    for seed in range(3):
        normals = np.random.default_rng(seed).normal(size=K * s)
        cmd, r0, _ = t._core(paper).probe_trial(paper._core(), normals)
        _, r2, _ = t._core(weighted).probe_trial(weighted._core(), normals)
        ds = t.ds.rollout(t.start, t.goal, cmd, mode="ds", robot=t.robot, scene=t.scene).final_distance
        assert r2 == pytest.approx(r0 - 2.0 * 100.0 * ds, abs=1e-9)


def test_the_convergence_stop_weighs_the_ds_path_by_default(blocked_reach):
    t = blocked_reach
    ds0 = t.rollout().final_distance  # the demonstrated means' DS test
    by_default = learn(t, NACConfig(stop="convergence", max_trials=2), seed=0)
    paper = learn(t, NACConfig(stop="convergence", max_trials=2, ds_weight=0.0), seed=0)
    w = reachrl._core.defaults()["bounds"]["convergence_ds_weight"]
    assert w > 0
    assert by_default.rewards[0] == pytest.approx(paper.rewards[0] - w * 100.0 * ds0, abs=1e-9)
    # the distance stop keeps the paper's reward
    assert learn(t, NACConfig(max_trials=2), seed=0).rewards[0] == paper.rewards[0]


def test_the_ds_test_is_recorded_at_every_evaluation(blocked_reach):
    res = learn(blocked_reach, NACConfig(stop="convergence", h_r=5, epsilon_r=50.0, max_trials=3000), seed=0)
    assert len(res.evaluation_ds_distances) == len(res.evaluation_rewards) == res.updates + 1
    assert res.evaluation_ds_distances[0] == pytest.approx(blocked_reach.rollout().final_distance, abs=1e-12)
    # the last record is the final means' DS path
    assert res.evaluation_ds_distances[-1] == pytest.approx(res.ds_distance, abs=1e-12)
    with pytest.raises(ValueError, match="ds_weight"):
        NACConfig(ds_weight=-1.0)
