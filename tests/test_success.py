"""Success a user can trust, beyond the paper's joint-space distance: a hand
tolerance in metres, a clearance that forbids sliding along an obstacle,
success judged on the movement brought to rest, and a contact term in the
reward; the final paths report their clearance."""

import numpy as np
import pytest

from reachrl import NACConfig, learn, learn_many
from reachrl.paper.config import ConfigError, load_config
from reachrl.world.ds import REST_SPEED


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


def test_settle_judges_the_movement_brought_to_rest(blocked_reach):
    # 0.5 mm at the hand: at T the arm is still arriving, so only the
    # movement brought to rest (what a task file exports) can meet it
    t = blocked_reach
    goal_hand = t.hand_path(t.goal)[0]
    cfg = NACConfig(max_trials=2000, hand_tolerance=0.0005, settle=True)
    results = learn_many(t, cfg, runs=4, progress=False)
    assert sum(r.success for r in results) >= 3
    needed = 0
    for r in results:
        if not r.success:
            continue
        at_t = np.linalg.norm(t.hand_path(r.ds_trajectory.positions)[-1] - goal_hand)
        settled = t.ds.settle(r.ds_trajectory, robot=t.robot, scene=t.scene)
        tail = slice(len(r.ds_trajectory.times), None)
        assert np.linalg.norm(t.hand_path(settled.positions)[-1] - goal_hand) <= 0.0005
        assert np.abs(settled.velocities[-1]).max() < REST_SPEED
        assert not settled.blocked[tail].any()
        assert min(float(t.robot.distance(q, t.scene)) for q in settled.positions[tail]) >= 0.0
        needed += at_t > 0.0005
    assert needed >= 1
    # judged at T, the same learners mostly run out of trials (measured: 1 of 4
    # within 2000 trials, against 4 of 4 in 56-101 trials)
    at_t_results = learn_many(t, cfg.replace(settle=False), runs=4, progress=False)
    assert sum(r.success for r in at_t_results) < sum(r.success for r in results)


def test_settle_is_a_switch(tmp_path):
    with pytest.raises(ValueError, match="settle must be True or False"):
        NACConfig(settle="yes")
    path = tmp_path / "c.toml"
    path.write_text("[nac]\nsettle = 1\n")
    with pytest.raises(ConfigError, match=r"\[nac\] NACConfig.settle must be True or False, got 1"):
        load_config(path)
    path.write_text("[nac]\nsettle = true\n")
    assert load_config(path).nac.settle is True
