"""Refactors and speed-ups keep learning results bit for bit.

``tests/data/golden_learning.json`` was written by ``tests/golden.py`` before
the core was reorganised (commit bc88c1f); every record must come out the
same: success, trial and update counts, and the SHA-256 of the final means,
the rewards and both final trajectories.
"""

import json

import pytest
from golden import GOLDEN, cases, record

import reachrl

EXPECTED = json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("name,task,config,seed,learner", cases(), ids=[c[0] for c in cases()])
def test_learning_results_are_bit_identical(name, task, config, seed, learner):
    got = record(reachrl.learn(task, config, seed=seed, learner=learner))
    assert got == EXPECTED[name]


def test_every_golden_record_is_checked():
    assert sorted(EXPECTED) == sorted(c[0] for c in cases())
