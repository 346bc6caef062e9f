"""Refactors and speed-ups keep learning results bit for bit.

``tests/data/golden_learning.json`` was written by ``tests/golden.py`` before
the core was reorganised (commit bc88c1f); every record must come out the
same: success, trial and update counts, and the SHA-256 of the final means,
the rewards and both final trajectories.
"""

import json
from pathlib import Path

import pytest
from golden import GOLDEN, cases, record

import reachrl
from reachrl import tasks

EXPECTED = json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("name,task,config,seed,learner", cases(), ids=[c[0] for c in cases()])
def test_learning_results_are_bit_identical(name, task, config, seed, learner):
    got = record(reachrl.learn(task, config, seed=seed, learner=learner))
    assert got == EXPECTED[name]


def test_every_golden_record_is_checked():
    assert sorted(EXPECTED) == sorted(c[0] for c in cases())


RESULTS = Path(__file__).parent.parent / "docs" / "results"


@pytest.mark.parametrize("experiment", ["fig7 distance stop", "fig9 start 23", "fig15 start 9"])
def test_the_committed_experiments_come_out_the_same(experiment):
    """Learners of the committed experiment summaries, run again one by one:
    the same successes and trial counts (the experiments number a learner
    ``1000 * start index + run``)."""
    from reachrl import learn_many
    from reachrl.config import default_config

    nac = default_config("box").nac
    if experiment == "fig7 distance stop":
        st = json.loads((RESULTS / "fig7" / "summary.json").read_text())["distance_stop"]
        task, cfg, first = tasks.box_task(), nac.replace(stop="distance"), 0
    else:
        name, start = experiment.split(" start ")
        i = int(start) - 1
        st = json.loads((RESULTS / name / "summary.json").read_text())["per_start"][i]
        task = tasks.box_task(start=tasks.box_starts()[i])
        cfg, first = nac.replace(mode="rl" if name == "fig9" else "ds+rl"), 1000 * i
    runs = st["runs"]
    got = learn_many(task, cfg, seed=0, learners=list(range(first, first + runs)), progress=False)
    assert sum(r.trials for r in got) == st["total_trials"]
    assert sum(r.success for r in got) == st["solved"]
    assert sum(r.trials == 1 for r in got) == st["first_trial"]
