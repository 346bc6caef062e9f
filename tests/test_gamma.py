"""Gamma learned with the means (beyond the paper): the exponent p of
``((T - t)/T)^p`` explored and stepped by a critic of its own."""

import numpy as np
import pytest
from problems import make_demos

from reachrl import GMR, DynamicalSystem, LearningResult, NACConfig, Task, learn, learn_many


@pytest.fixture(scope="module")
def short_reach():
    """A free 3-joint reach of 0.5 s whose attractor cannot settle under eq
    11's gamma: the DS path ends 0.12 rad from the goal."""
    demos = make_demos(np.random.default_rng(4))
    ds = DynamicalSystem(dof=3, dt=0.02, duration=0.5)
    basis = GMR(4).fit(demos).modulation_basis(ds.times)
    start = demos.mean_start()
    return Task(basis, start, start + np.array([0.3, -0.2, 0.1]), ds, name="short reach")


def test_a_learned_gamma_reaches_sooner(short_reach):
    assert short_reach.rollout().final_distance > 0.1
    fixed = learn_many(short_reach, NACConfig(ds_weight=1.0, max_trials=2000), runs=8, progress=False)
    learned = learn_many(short_reach, NACConfig(ds_weight=1.0, learn_gamma=True, max_trials=2000), runs=8, progress=False)
    assert all(r.success for r in fixed) and all(r.success for r in learned)
    assert all(r.gamma_power == 2.0 for r in fixed)
    # handing over to the attractor earlier (p > 2) is the way this reach is learned faster
    assert sum(r.gamma_power > 2.0 for r in learned) >= 6
    assert np.median([r.trials for r in learned]) < np.median([r.trials for r in fixed])
    for r in learned:
        assert 0.25 <= r.gamma_power <= 16.0
        again = short_reach.ds.__class__(dof=3, dt=0.02, duration=0.5, gamma_power=r.gamma_power)
        redo = again.rollout(short_reach.start, short_reach.goal, short_reach.modulation(r.means))
        np.testing.assert_allclose(redo.positions, r.ds_trajectory.positions, atol=1e-12)  # the final path used the learned p


def test_the_learned_exponent_is_saved(short_reach, tmp_path):
    r = learn(short_reach, NACConfig(ds_weight=1.0, learn_gamma=True, max_trials=500), seed=2)
    back = LearningResult.load(r.save(tmp_path / "r.npz"))
    assert back.gamma_power == r.gamma_power


def test_learning_gamma_needs_the_ds_term_and_a_bool():
    for kw, message in [
        (dict(learn_gamma=True), "learn_gamma needs ds\\+rl mode and ds_weight > 0"),
        (dict(learn_gamma=True, ds_weight=1.0, mode="rl"), "learn_gamma needs ds\\+rl mode"),
        (dict(learn_gamma=1), "learn_gamma must be True or False"),
        (dict(gamma_sigma=0.0), "gamma_sigma must lie in"),
    ]:
        with pytest.raises(ValueError, match=message):
            NACConfig(**kw)
