"""Success a user can trust, beyond the paper's joint-space distance: a hand
tolerance in metres, a clearance that forbids sliding along an obstacle,
and a contact term in the reward; the final paths report their clearance."""

import numpy as np
import pytest

from reachrl import NACConfig, learn, learn_many


def test_final_paths_report_their_clearance(blocked_reach):
    t = blocked_reach
    res = learn(t, NACConfig(max_trials=400), seed=3)
    traj = res.ds_trajectory
    expected = min(float(t.robot.distance(q, t.scene)) for q in traj.positions)
    assert res.ds_clearance == pytest.approx(expected, abs=1e-12)
    if traj.blocked.any():
        # a blocked step keeps only a free partial step: the arm grazes the obstacle
        assert 0.0 < res.ds_clearance < 1e-3


def test_a_clearance_forbids_paths_that_slide_along_the_obstacle(blocked_reach):
    paper = NACConfig(max_trials=2000, sigma_min=0.0, clearance=None, c4=0.0)
    plain = learn_many(blocked_reach, paper, runs=4, progress=False)
    assert any(r.ds_trajectory.blocked.any() for r in plain if r.success)  # the paper's rule allows sliding
    cfg = NACConfig(max_trials=2000, clearance=0.005, c4=10.0)
    clear = learn_many(blocked_reach, cfg, runs=4, progress=False)
    assert sum(r.success for r in clear) >= 3
    for r in clear:
        if r.success:
            assert not r.ds_trajectory.blocked.any() and r.ds_clearance >= 0.005
            assert r.ds_trajectory.final_distance < cfg.success_distance


def test_a_hand_tolerance_is_met_in_metres(blocked_reach):
    t = blocked_reach
    cfg = NACConfig(max_trials=2000, hand_tolerance=0.004)
    res = learn(t, cfg, seed=1)
    goal_hand = t.hand_path(t.goal)[0]
    end = t.hand_path(res.ds_trajectory.positions)[-1]
    assert res.success and np.linalg.norm(end - goal_hand) <= 0.004


def test_the_contact_term_costs_c4_per_blocked_step(blocked_reach):
    t = blocked_reach
    K, s = t.basis.mu.shape
    base, contact = NACConfig(c4=0.0), NACConfig(c4=10.0)
    hits = 0
    for seed in range(6):
        normals = np.random.default_rng(seed).normal(size=K * s) * 0.3  # near the demonstrated path, into the plate
        cmd, r0, _ = t._core(base).probe_trial(base._core(), normals)
        _, r1, _ = t._core(contact).probe_trial(contact._core(), normals)
        blocked = t.ds.rollout(t.start, t.goal, cmd, mode="modulation", robot=t.robot, scene=t.scene).blocked.sum()
        hits += blocked > 0
        assert r1 == pytest.approx(r0 - 10.0 * blocked, abs=1e-9)
    assert hits > 0


def test_the_defaults_learn_paths_that_never_touch(blocked_reach):
    results = learn_many(blocked_reach, NACConfig(max_trials=2000), runs=4, progress=False)
    assert all(r.success for r in results)
    for r in results:
        assert not r.ds_trajectory.blocked.any() and r.ds_clearance > 0.0


def test_bad_success_options_are_refused(blocked_reach):
    for kw, message in [
        (dict(clearance=-0.01), "clearance must be non-negative"),
        (dict(hand_tolerance=0.0), "hand_tolerance must be positive"),
        (dict(clearance="far"), "clearance must be a number"),
        (dict(c4=-1.0), "c4 must be a non-negative number"),
    ]:
        with pytest.raises(ValueError, match=message):
            NACConfig(**kw)
