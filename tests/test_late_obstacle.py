"""The late-obstacle experiment: its candidates are what it says they are
(met only after 60 % of the movement, start and goal free, the
modulation-only path blocked too), and the experiment runs, resumes,
reports and views."""

import numpy as np
import pytest

from reachrl.paper import report, tasks
from reachrl.paper.experiments import registry as experiments
from reachrl.paper.experiments.late_obstacle import (
    LATE_BANDS,
    LATE_FRACTION,
    LATE_MODES,
    LATE_SHAPES,
    LateCandidate,
    bands,
    census,
    choose,
    with_obstacle,
)
from reachrl.viewer import views_of


@pytest.fixture(scope="module")
def coarse():
    base = tasks.box_task()
    return base, *census(base, coarse=True)


def test_every_candidate_is_met_late_with_free_ends(coarse):
    base, late, counts = coarse
    assert late, "the coarse grid holds late obstacles"
    n = base.ds.n_samples
    for c in late:
        task = with_obstacle(base, c.obstacle)
        # the ends are free by the exact distance, not only by the boolean test
        assert task.robot.distance(task.start, task.scene) > 0 and task.robot.distance(task.goal, task.scene) > 0
        blocked = task.rollout().blocked
        first = int(np.argmax(blocked))
        assert blocked.any() and not blocked[:first].any()
        assert first / (n - 1) == pytest.approx(c.first_contact) and first / (n - 1) >= LATE_FRACTION
        assert int(blocked.sum()) == c.blocked_steps
        assert task.rollout(mode="modulation").blocked.any()
        assert LateCandidate.from_dict(c.to_dict()) == c
    # every grid point falls in exactly one class
    for shape, c in counts.items():
        assert shape in LATE_SHAPES
        assert c["points"] == sum(v for k, v in c.items() if k != "points")
    assert sum(c["late"] for c in counts.values()) == len(late)


def test_a_task_without_late_obstacles_is_refused(monkeypatch, tmp_path):
    import reachrl.paper.experiments.late_obstacle as lo

    monkeypatch.setattr(lo, "LATE_FRACTION", 1.01)  # nothing can be met that late
    with pytest.raises(ValueError, match="no late obstacle on this task"):
        experiments.run("late-obstacle", tmp_path / "none", quick=True, runs=1, progress=False)


def test_a_screen_of_other_settings_is_not_reused(tmp_path):
    from reachrl._io import write_json

    out = tmp_path / "late"
    out.mkdir()
    write_json(out / "screen.json", {"settings": {"seed": 99}, "rows": []})  # left by another run
    s = experiments.run("late-obstacle", out, quick=True, runs=1, progress=False)
    assert s["chosen"] and s["screen"]["runs"] == 1


def test_the_hardest_of_each_band_is_chosen():
    def row(first, solved, med, shape="cube"):
        return {"shape": shape, "first_contact": first, "solved": solved, "runs": 4, "median_trials": med}

    rows = [row(0.61, 4, 30), row(0.65, 3, 20), row(0.72, 4, 50), row(0.74, 4, 80), row(0.95, 4, 10)]
    assert choose(rows) == [rows[1], rows[3], rows[4]]
    b = bands(rows)
    assert [x["candidates"] for x in b] == [2, 2, 0, 1] and len(b) == len(LATE_BANDS)
    assert b[0]["all_solved"] == 1 and b[0]["max_median_trials"] == 30 and b[2]["median_trials"] is None


def test_the_experiment_runs_resumes_reports_and_views(tmp_path):
    out = tmp_path / "late"
    kw = dict(quick=True, runs=2, progress=False)
    s = experiments.run("late-obstacle", out, **kw)
    assert s["late_candidates"] == sum(c["late"] for c in s["census"].values()) > 0
    assert 1 <= len(s["chosen"]) <= len(LATE_BANDS)
    for per in s["groups"].values():
        assert list(per) == list(LATE_MODES)
        assert per["fixed gamma, DS term"]["median_gamma_power"] == 2.0
        for st in per.values():
            assert st["runs"] == 2 and 1 <= st["median_trials"] <= 3000
    for name in ("late_obstacle_screen.png", "late_obstacle.png", "late_obstacle_paths.png", "screen.json", "data.npz"):
        assert (out / name).is_file()
    # resuming reuses the screen and the learners: the same summary
    screened = (out / "screen.json").stat().st_mtime_ns
    again = experiments.run("late-obstacle", out, **kw)
    assert again["groups"] == s["groups"] and again["chosen"] == s["chosen"]
    assert (out / "screen.json").stat().st_mtime_ns == screened
    summaries = {"late-obstacle": s}
    assert "learned gamma" in report.late_obstacle(summaries)
    assert report.late_obstacle_screen(summaries).count("\n") == 1 + len(LATE_BANDS)
    views, _ = views_of(out)
    assert len(views) == len(s["chosen"])
