"""The episodic Natural Actor-Critic (eq 15-32): one learner against the NumPy
reference, on blocked reaches, and its refusals."""

import numpy as np
import pytest
import reference as ref

import reachrl
from reachrl import Box, NACConfig, Scene, Task, learn, learn_many


def ds_args(task):
    ds = task.ds
    lim = ds.joint_limits
    return dict(alpha=ds.alpha, beta=ds.beta, dt=ds.dt, T=ds.duration, qmin=lim[:, 0], qmax=lim[:, 1], contact=ds.contact)


@pytest.mark.parametrize("exploration", ["episode", "step"])
@pytest.mark.parametrize(("scale", "floor", "c4"), [(1.0, 0.0, 0.0), (0.7, 0.0, 0.0), (1.0, 0.1, 10.0), (0.7, 0.3, 2.5)])
def test_one_trial_matches_the_numpy_reference(blocked_reach, exploration, scale, floor, c4):
    task = blocked_reach
    cfg = NACConfig(exploration=exploration, sigma_scale=scale, sigma_min=floor, c4=c4)
    b = task.basis
    N, K = b.h.shape
    s = b.mu.shape[1]
    rng = np.random.default_rng(5)
    arm, scene = task.robot, task.scene
    blocks = lambda q: arm.in_collision(q, scene)
    hit = 0
    for _ in range(6):
        normals = rng.normal(size=(K * s) if exploration == "episode" else (N * s)) * 2.0
        cmd, R, phis = task._core(cfg).probe_trial(cfg._core(), normals)
        cmd_ref, R_ref, phis_ref = ref.nac_trial(
            b.h,
            b.c,
            b.sigma,
            b.component_cov,
            b.mu,
            normals,
            task.start,
            task.goal,
            ds_args(task),
            exploration=exploration,
            sigma_scale=scale,
            sigma_min=floor,
            contact_weight=c4,
            blocks=blocks,
        )
        np.testing.assert_allclose(cmd, cmd_ref, atol=1e-9)
        assert R == pytest.approx(R_ref, abs=1e-9)
        assert len(phis) == K
        for p, pr in zip(phis, phis_ref):
            np.testing.assert_allclose(p, pr, atol=1e-9, rtol=1e-12)
        pos, _, blocked = ref.rollout(task.start, task.goal, cmd_ref, mode="modulation", blocks=blocks, **ds_args(task))
        hit += blocked.any()
    assert hit > 0  # the reference's contact model (slide) was exercised


def test_forbidden_reward_matches_the_reference(blocked_reach):
    t = blocked_reach
    hand0 = t.robot.hand_position(t.rollout(mode="modulation").positions)
    zone = Box(hand0[30], [0.04, 0.04, 0.04], name="zone")
    task = Task(t.basis, t.start, t.goal, t.ds, t.robot, Scene(t.scene.obstacles, [zone]), reward="forbidden")
    cfg = NACConfig(c1=1.0, c2=1000.0, c3=1000.0, sigma_min=0.1)
    rng = np.random.default_rng(1)
    K, s = t.basis.mu.shape
    for _ in range(4):
        normals = rng.normal(size=K * s) * 0.3
        _, R, _ = task._core(cfg).probe_trial(cfg._core(), normals)
        _, R_ref, _ = ref.nac_trial(
            t.basis.h,
            t.basis.c,
            t.basis.sigma,
            t.basis.component_cov,
            t.basis.mu,
            normals,
            t.start,
            t.goal,
            ds_args(t),
            sigma_min=0.1,
            weights=(1.0, 1000.0, 1000.0),
            contact_weight=cfg.c4,
            reward="forbidden",
            blocks=lambda q: t.robot.in_collision(q, t.scene),
            in_forbidden=lambda q: task.scene.in_forbidden(t.robot.hand_position(q)),
        )
        assert R == pytest.approx(R_ref, abs=1e-9)
        assert R < -1000  # the hand passed through the zone


def test_learner_solves_a_blocked_reach_in_ds_rl_mode(blocked_reach):
    task = blocked_reach
    unlearned = task.rollout()
    assert unlearned.blocked.any() and unlearned.final_distance > 0.3
    cfg = NACConfig(max_trials=2000)
    res = learn(task, cfg, seed=3)
    assert res.success and 1 < res.trials < 500 and res.updates >= 1
    traj = res.ds_trajectory
    assert traj.final_distance < cfg.success_distance
    assert not task.robot.in_collision(traj.positions, task.scene).any()
    assert len(res.rewards) == res.trials and res.means.shape == task.basis.mu.shape
    np.testing.assert_allclose(res.ds_hand, task.robot.hand_position(traj.positions), atol=1e-12)
    assert res.ds_distance == pytest.approx(traj.final_distance, abs=1e-15)


def test_rl_alone_needs_more_trials_and_lands_the_modulation(blocked_reach):
    res = learn_many(blocked_reach, NACConfig(mode="rl"), runs=3, progress=False)
    ds_rl = learn_many(blocked_reach, NACConfig(), runs=3, progress=False)
    assert all(r.success for r in res)
    assert all(r.modulation_trajectory.final_distance < 0.05 for r in res)
    assert np.mean([r.trials for r in res]) > np.mean([r.trials for r in ds_rl])


def test_success_at_once_is_one_trial_without_updates(blocked_reach):
    t = blocked_reach
    free = Task(t.basis, t.start, t.goal, t.ds, t.robot, Scene())
    res = learn(free, seed=0)
    assert res.success and res.trials == 1 and res.updates == 0 and len(res.rewards) == 1


def test_bad_configs_raise_value_errors(blocked_reach):
    for kw in [
        dict(alpha_learn=-1.0),
        dict(h=0),
        dict(sigma_scale=0.0),
        dict(sigma_min=-0.1),
        dict(sigma_min=float("nan")),
        dict(beta_f=0.0),
        dict(beta_f=1.5),
        dict(exploration="white"),
        dict(max_trials=0),
        dict(epsilon=float("nan")),
        dict(c2=-5.0),
        dict(h=2.5),
    ]:
        with pytest.raises(ValueError):
            NACConfig(**kw)
    with pytest.raises(ValueError, match="unknown NACConfig key"):
        NACConfig.from_dict({"alpha": 1.0})
    t = blocked_reach
    short = t.ds.__class__(robot=t.robot, duration=1.0)
    with pytest.raises(ValueError, match="basis has"):
        Task(t.basis, t.start, t.goal, short, t.robot, t.scene)
    with pytest.raises(ValueError, match="seed"):
        learn(t, seed=-1)
    with pytest.raises(ValueError, match="disagree on the number of learners"):
        learn_many([t, t], NACConfig(), seeds=[1, 2, 3], progress=False)
    inside = Scene([Box(t.robot.hand_position(t.start), [0.05] * 3)])
    with pytest.raises(ValueError, match="start configuration is in collision"):
        learn(Task(t.basis, t.start, t.goal, t.ds, t.robot, inside))


def test_joint_critic_basis_and_learning(blocked_reach):
    task = blocked_reach
    K, s = task.basis.mu.shape
    normals = np.random.default_rng(4).normal(size=K * s)
    per = NACConfig()
    joint = NACConfig(critic="joint")
    _, r1, phis = task._core(per).probe_trial(per._core(), normals)
    _, r2, (phi,) = task._core(joint).probe_trial(joint._core(), normals)
    assert r1 == r2
    # one critic over all K*s means: [1, score_1, ..., score_K]
    np.testing.assert_array_equal(phi, np.concatenate([[1.0]] + [p[1:] for p in phis]))
    res = learn_many(task, joint.replace(max_trials=3000), runs=3, progress=False)
    assert sum(r.success for r in res) >= 2
    for r in res:
        if r.success:
            assert not task.robot.in_collision(r.ds_trajectory.positions, task.scene).any()


def test_convergence_stop_records_the_reward_of_the_means(blocked_reach):
    res = learn(blocked_reach, NACConfig(stop="convergence", h_r=5, epsilon_r=50.0, max_trials=3000), seed=0)
    assert res.trials < 3000  # stopped by convergence, not by the budget
    # trial 1 and then one evaluation after every update, in trial order
    assert len(res.evaluation_rewards) == res.updates + 1
    assert res.evaluation_trials[0] == 1 and np.all(np.diff(res.evaluation_trials) > 0)
    # the first evaluation is trial 1's reward: the demonstrated means, no noise
    assert res.evaluation_rewards[0] == res.rewards[0]


def test_values_that_cannot_work_are_refused_with_the_bound(blocked_reach):
    # a huge weight overflowed the critic: 300 trials, 0 updates, no error
    with pytest.raises(ValueError, match="NACConfig.c2 must be at most 1e"):
        NACConfig(c2=1e308)
    # alpha * dt far above 1: the Euler step of eq 8-9 diverges
    with pytest.raises(ValueError, match=r"alpha \* dt must be at most 1"):
        reachrl.DynamicalSystem(alpha=1e9, beta=1e9, dof=2)
    with pytest.raises(ValueError, match=r"beta \* dt must be at most 1"):
        reachrl.DynamicalSystem(alpha=10.0, beta=60.0, dof=2)


# -- a race of learners (beyond the paper) -----------------------------------------
def test_a_race_returns_the_success_of_fewest_trials_whatever_the_threads(blocked_reach):
    config = NACConfig(max_trials=400)
    alone = learn_many(blocked_reach, config, seed=5, learners=list(range(3, 9)), threads=2)
    solved = [(r.trials, 3 + i) for i, r in enumerate(alone) if r.success]
    assert solved, "the race needs a success to be judged"
    trials, winner = min(solved)
    for threads in (1, 2):
        r = learn(blocked_reach, config, seed=5, learner=3, race=6, threads=threads)
        assert r.success and r.trials == trials and r.learner == winner
        np.testing.assert_array_equal(r.means, alone[winner - 3].means)
        np.testing.assert_array_equal(r.rewards, alone[winner - 3].rewards)


def test_a_race_under_the_convergence_stop_returns_its_winner_learned_to_its_stop(blocked_reach):
    # the winner leads from its first success on and goes on learning to its
    # own stop; it used to be stopped as a loser, and the race had no answer
    first = learn_many(blocked_reach, NACConfig(max_trials=400), seed=5, learners=list(range(3, 7)), threads=2)
    trials, winner = min((r.trials, 3 + i) for i, r in enumerate(first) if r.success)
    config = NACConfig(max_trials=400, stop="convergence")
    alone = learn(blocked_reach, config, seed=5, learner=winner)
    assert alone.trials > trials
    for threads in (1, 2):
        r = learn(blocked_reach, config, seed=5, learner=3, race=4, threads=threads)
        assert r.learner == winner and r.trials == alone.trials
        np.testing.assert_array_equal(r.rewards, alone.rewards)


def test_a_learner_runs_its_trials_ahead_on_spare_threads_and_learns_the_same(blocked_reach):
    # on more threads than learners, each learner's next trials run ahead on
    # the spare ones (dropped and run again when an update moves the means)
    for config in (NACConfig(max_trials=400), NACConfig(max_trials=300, stop="convergence")):
        one = learn(blocked_reach, config, seed=5, learner=6, threads=1)
        assert one.updates > 1
        for threads in (2, 3, 5):
            r = learn(blocked_reach, config, seed=5, learner=6, threads=threads)
            assert (r.trials, r.updates, r.success) == (one.trials, one.updates, one.success)
            np.testing.assert_array_equal(r.rewards, one.rewards)
            np.testing.assert_array_equal(r.means, one.means)
            np.testing.assert_array_equal(r.ds_trajectory.positions, one.ds_trajectory.positions)
            np.testing.assert_array_equal(r.modulation_trajectory.positions, one.modulation_trajectory.positions)
    # a race of two on four threads: two lanes a learner
    alone = learn_many(blocked_reach, NACConfig(max_trials=400), seed=5, learners=[3, 4], threads=1)
    trials, winner = min((r.trials, 3 + i) for i, r in enumerate(alone) if r.success)
    r = learn(blocked_reach, NACConfig(max_trials=400), seed=5, learner=3, race=2, threads=4)
    assert (r.learner, r.trials) == (winner, trials)
    np.testing.assert_array_equal(r.rewards, alone[winner - 3].rewards)


def test_bad_races_are_refused(blocked_reach):
    for race, match in ((0, "race must be a number of learners"), (True, "race must be"), (2.5, "race must be")):
        with pytest.raises(ValueError, match=match):
            learn(blocked_reach, race=race)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="race runs NAC learners"):
        learn(blocked_reach, race=2, method="pibb")
