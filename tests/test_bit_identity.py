"""Refactors and speed-ups keep learning results bit for bit, on any machine.

The golden learners start from the stored tables of
``tests/data/golden_tasks.npz`` (``tests/golden.py``), so the core sees the
same floats whatever the CPU, and every record must come out the same:
success, trial and update counts, and the SHA-256 of the final means, the
rewards and both final trajectories.

The committed experiments are rerun from the pipeline as a user runs it
(demonstrations, EM, GMR): that fit rounds with the CPU's BLAS kernels, so
they are compared by their statistics (docs/design.md, "Reproducibility").
"""

import json
import math

import numpy as np
import pytest
from committed import EXPERIMENTS, committed_experiment
from golden import GOLDEN, cases, fitted_tasks, record, stored_tasks

import reachrl
from reachrl.imitation.gmr import ModulationBasis

EXPECTED = json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("name,task,config,seed,learner", cases(), ids=[c[0] for c in cases()])
def test_learning_results_are_bit_identical(name, task, config, seed, learner):
    got = record(reachrl.learn(task, config, seed=seed, learner=learner))
    assert got == EXPECTED[name]


def test_every_golden_record_is_checked():
    assert sorted(EXPECTED) == sorted(c[0] for c in cases())


def test_the_stored_tasks_are_the_fitted_ones_to_blas_rounding():
    """The stored tables are what the pipeline fits on this machine, up to
    the rounding of BLAS kernels (measured across OpenBLAS kernels: 6.3e-14
    at most, docs/results/reproducibility.json); the start, goal, scene and
    system constants do not pass through BLAS and are equal exactly."""
    stored, fitted = stored_tasks(), fitted_tasks()
    assert sorted(stored) == sorted(fitted)
    for name, s in stored.items():
        f = fitted[name]
        for field in ModulationBasis.__dataclass_fields__:
            np.testing.assert_allclose(getattr(f.basis, field), getattr(s.basis, field), rtol=1e-9, atol=1e-12, err_msg=field)
        np.testing.assert_array_equal(f.start, s.start)
        np.testing.assert_array_equal(f.goal, s.goal)
        assert (f.ds.alpha, f.ds.beta, f.ds.dt, f.ds.duration) == (s.ds.alpha, s.ds.beta, s.ds.dt, s.ds.duration)
        assert [o.name for o in f.scene.obstacles] == [o.name for o in s.scene.obstacles]
        for a, b in zip(f.scene.obstacles, s.scene.obstacles, strict=True):
            np.testing.assert_allclose([*a.center, *a.size, *a.rpy], [*b.center, *b.size, *b.rpy], rtol=0, atol=1e-12)


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_the_committed_experiments_learn_as_well(experiment):
    """The committed experiment's learners, run again from the pipeline:
    the same statistics within what another CPU's rounding can move.

    One ulp in a fitted mean can change a chaotic learner's trial count
    (measured: 6 and 5 of 22 learners of Fig 9's start 23 under two other
    OpenBLAS kernels, its total moving from 43 527 to 45 090 or 42 321). So success and
    first-trial counts may differ by one learner, and the mean trial count by
    two standard errors of the committed runs (a learner worse in earnest,
    every trial count up by a third, fails at Fig 9's and Fig 15's starts)."""
    got, st = committed_experiment(experiment)
    runs = st["runs"]
    assert len(got) == runs
    assert abs(sum(r.success for r in got) - st["solved"]) <= 1
    assert abs(sum(r.trials == 1 for r in got) - st["first_trial"]) <= 1
    mean = sum(r.trials for r in got) / runs
    assert abs(mean - st["mean_trials"]) <= 2 * st["std_trials"] / math.sqrt(runs), (mean, st["mean_trials"])
