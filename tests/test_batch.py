"""Many learners in parallel: ``learn_many``'s calls, determinism whatever the
threads and splits, streaming, Ctrl-C and failing callbacks."""

import numpy as np
import pytest

import reachrl
from reachrl import NACConfig, learn, learn_many


def test_the_common_call_runs_distinct_learners(blocked_reach):
    cfg = NACConfig(mode="rl", max_trials=200)
    res = learn_many(blocked_reach, cfg, runs=4, seed=7, progress=False)
    assert [r.learner for r in res] == [0, 1, 2, 3] and {r.seed for r in res} == {7}
    # distinct learners explore differently
    assert len({r.rewards[1] for r in res}) == 4
    for r in res:
        again = learn(blocked_reach, cfg, seed=7, learner=r.learner)
        np.testing.assert_array_equal(again.rewards, r.rewards)


def test_identical_learners_are_refused_unless_asked(blocked_reach):
    cfg = NACConfig(mode="rl", max_trials=50)
    with pytest.raises(ValueError, match="identical results"):
        learn_many(blocked_reach, cfg, seeds=[0] * 3, learners=[1, 1, 2], progress=False)
    same = learn_many(blocked_reach, cfg, seeds=[0, 0], learners=[1, 1], allow_duplicates=True, progress=False)
    np.testing.assert_array_equal(same[0].rewards, same[1].rewards)
    # the same learner index under other seeds is a different learner
    assert len(learn_many(blocked_reach, cfg, seeds=[0, 1], learners=[1, 1], progress=False)) == 2


def test_bad_calls_name_the_argument(blocked_reach):
    with pytest.raises(ValueError, match="disagree"):
        learn_many(blocked_reach, NACConfig(), runs=3, learners=[0, 1], progress=False)
    with pytest.raises(ValueError, match="runs"):
        learn_many(blocked_reach, NACConfig(), runs=-1, progress=False)
    with pytest.raises(ValueError, match="threads"):
        learn_many(blocked_reach, NACConfig(), runs=2, threads=0, progress=False)
    with pytest.raises(ValueError, match=r"tasks\[1\]"):
        learn_many([blocked_reach, "box"], NACConfig(), progress=False)


def test_same_seeds_same_results_whatever_threads_and_splits(blocked_reach):
    cfg = NACConfig(mode="rl", max_trials=600)
    seeds = [10, 11, 12, 13]
    ids = [0, 1, 2, 3]
    one = learn_many(blocked_reach, cfg, seeds=seeds, learners=ids, threads=1, progress=False)
    two = learn_many(blocked_reach, cfg, seeds=seeds, learners=ids, threads=2, progress=False)
    split = learn_many(blocked_reach, cfg, seeds=seeds[:1], learners=[0], threads=2, progress=False) + learn_many(
        blocked_reach, cfg, seeds=seeds[1:], learners=[1, 2, 3], threads=1, progress=False
    )
    single = [learn(blocked_reach, cfg, s, i) for i, s in zip(ids, seeds)]
    for a, b, c, d in zip(one, two, split, single):
        np.testing.assert_array_equal(a.rewards, b.rewards)
        np.testing.assert_array_equal(a.rewards, c.rewards)
        np.testing.assert_array_equal(a.rewards, d.rewards)
        np.testing.assert_array_equal(a.means, b.means)
        assert a.trials == b.trials == c.trials == d.trials
    assert len({r.rewards.tobytes() for r in one}) == 4  # different seeds, different runs


def test_results_stream_to_the_callback_as_learners_finish(blocked_reach):
    seen = {}
    res = learn_many(
        blocked_reach, NACConfig(mode="rl", max_trials=100), runs=5, progress=False, on_result=lambda i, r: seen.setdefault(i, r)
    )
    assert sorted(seen) == [0, 1, 2, 3, 4]
    assert all(seen[i] is res[i] for i in range(5))


def test_ctrl_c_keeps_finished_learners(blocked_reach):
    cfg = NACConfig(mode="rl", max_trials=300, success_distance=1e-6)  # never succeeds: runs to the budget
    pressed = []

    def press_ctrl_c(i, result):
        # Ctrl-C as the first learner's result arrives: independent of the
        # machine's speed, many learners are still running then.
        if not pressed:
            pressed.append(i)
            raise KeyboardInterrupt

    with pytest.raises(reachrl.Interrupted) as info:
        learn_many(blocked_reach, cfg, runs=200, threads=2, progress=True, on_result=press_ctrl_c)
    results = info.value.results
    assert len(results) == 200
    finished = [r for r in results if r is not None]
    assert 0 < len(finished) < 200
    assert all(r.trials == 300 for r in finished)  # cancelled learners are not reported
    # what finished is what an uninterrupted run gives
    first = pressed[0]
    again = learn(blocked_reach, cfg, seed=0, learner=first)
    np.testing.assert_array_equal(again.rewards, results[first].rewards)


def test_a_failing_callback_stops_the_batch(blocked_reach):
    calls = []

    def fail(i, result):
        calls.append(i)
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        learn_many(blocked_reach, NACConfig(mode="rl", max_trials=300), runs=50, progress=False, on_result=fail)
    assert len(calls) == 1
