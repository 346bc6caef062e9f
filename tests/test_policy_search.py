"""Black-box policy search on the NAC's engine: a sample scores as the NAC
trial of its exploration, every method improves a toy reach and solves the
box task, results do not depend on threads, bad settings are refused."""

import json
import subprocess
import sys

import numpy as np
import pytest
from problems import make_demos

import reachrl
from reachrl import GMR, DynamicalSystem, NACConfig, Task, learn, learn_many
from reachrl.learning.policy_search import CMAESConfig, PIBBConfig, PoWERConfig, exploration_factor, method_config
from reachrl.paper import tasks

BLACK_BOX = ["pibb", "power", "cmaes"]


@pytest.fixture(scope="module")
def toy():
    """A free 3-joint reach whose demonstrated modulation, in the modulation
    alone, ends 0.3 rad from the goal: learning must move the means."""
    demos = make_demos(np.random.default_rng(4))
    ds = DynamicalSystem(dof=3, dt=demos.dt, duration=demos.mean_duration)
    basis = GMR(4).fit(demos).modulation_basis(ds.times)
    end = ds.rollout(demos.mean_start(), demos.mean_goal(), basis.modulation(), mode="modulation").final_position
    return Task(basis, demos.mean_start(), end + np.array([0.3, -0.2, 0.1]), ds, name="toy")


def test_a_sample_scores_as_the_nac_trial_of_its_exploration(blocked_reach):
    task = blocked_reach
    cfg = NACConfig(sigma_min=0.1)
    K, s = task.basis.mu.shape
    L = exploration_factor(task, cfg)
    rng = np.random.default_rng(2)
    normals = [rng.normal(size=K * s) * 1.5 for _ in range(4)]
    thetas = np.stack([task.basis.mu + np.einsum("kij,kj->ki", L, z.reshape(K, s)) for z in normals])
    scores = task._core(cfg).score_many(cfg._core(), thetas)
    for z, score in zip(normals, scores):
        _, r, _ = task._core(cfg).probe_trial(cfg._core(), z)
        assert score == pytest.approx(r, abs=1e-9, rel=1e-12)


@pytest.mark.parametrize("method", BLACK_BOX)
def test_each_method_improves_a_toy_reach(toy, method):
    cfg = NACConfig(mode="rl", max_trials=3000)
    res = learn(toy, cfg, seed=1, method=method)
    assert res.success and res.modulation_distance < cfg.success_distance
    assert res.trials == len(res.rewards) and res.updates >= 1
    assert res.evaluation_rewards[-1] > res.evaluation_rewards[0]  # the learned means score better than the demonstrated
    assert res.evaluation_trials[-1] <= res.trials


@pytest.mark.parametrize("method", BLACK_BOX)
def test_each_method_solves_the_box_task(method):
    """In ds+rl mode with the reward term of the dynamical-system path (the
    paper's reward scores the modulation alone, which these methods then
    drive to the goal while the tested path stays blocked)."""
    task = tasks.box_task()
    cfg = tasks.default_config("box").nac.replace(max_trials=3000, ds_weight=1.0)
    results = learn_many(task, cfg, runs=12, seed=0, method=method, progress=False)
    assert sum(r.success for r in results) >= 10
    for r in results:
        if r.success:
            assert r.ds_distance < cfg.success_distance and r.trials <= 3000


def test_results_do_not_depend_on_threads():
    code = (
        "import json, reachrl; from reachrl.paper import config, tasks; t = tasks.box_task(); "
        "c = config.default_config('box').nac.replace(max_trials=400); "
        "rs = [reachrl.learn(t, c, seed=3, learner=1, method=m) for m in ('pibb', 'power', 'cmaes')]; "
        "print(json.dumps([[r.trials, r.means.tolist(), r.rewards.tolist()] for r in rs]))"
    )
    runs = []
    for threads in ("1", "2"):
        env = {**__import__("os").environ, "RAYON_NUM_THREADS": threads}
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout
        runs.append(json.loads(out))
    assert runs[0] == runs[1]


def test_bad_settings_are_refused(toy):
    for bad, message in [
        (lambda: PIBBConfig(samples=1), "PIBBConfig.samples"),
        (lambda: PIBBConfig(covariance_decay=1.5), "PIBBConfig.covariance_decay"),
        (lambda: PoWERConfig(temperature=0.0), "PoWERConfig.temperature"),
        (lambda: CMAESConfig(popsize=1), "CMAESConfig.popsize"),
        (lambda: method_config("pibb", {"sample": 3}), "unknown PIBBConfig key"),
        (lambda: learn(toy, NACConfig(mode="rl"), method="ga"), "method must be one of"),
        (lambda: learn(toy, NACConfig(mode="rl", exploration="step"), method="pibb"), "episode exploration"),
        (lambda: learn(toy, NACConfig(mode="rl"), method="pibb", settings=CMAESConfig()), "must be a PIBBConfig"),
    ]:
        with pytest.raises(ValueError, match=message):
            bad()
    with pytest.raises(ValueError, match="shape"):
        toy._core(NACConfig()).score_many(NACConfig()._core(), np.zeros((2, 1, 3)))


def test_threads_for_a_black_box_method_are_named_not_silently_dropped(toy):
    # the method scores its generations on the core's pool; threads is the NAC's
    with pytest.warns(UserWarning, match="threads applies to the NAC's learners; pibb scores"):
        res = learn(toy, NACConfig(mode="rl", max_trials=20), method="pibb", threads=2)
    assert res.trials == 20


def test_the_methods_stop_as_the_nac_does(toy):
    for method in BLACK_BOX:
        res = learn(toy, NACConfig(mode="rl", max_trials=50, success_distance=1e-9), seed=0, method=method)
        assert not res.success and res.trials == 50  # the budget counts every sample
        conv = learn(toy, NACConfig(mode="rl", max_trials=3000, stop="convergence", h_r=5, epsilon_r=1.0), method=method)
        assert len(conv.evaluation_trials) >= 6  # one evaluation a generation, until they settle
        assert reachrl.LearningResult.from_arrays(conv.to_arrays()).trials == conv.trials
