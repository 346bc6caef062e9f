"""The reachrl command line and resumable experiments."""

import json
import subprocess
import sys

import numpy as np
import pytest

from reachrl import LearningResult
from reachrl.cli import main
from reachrl.paper.experiments import registry as experiments


def test_help_explains_every_command():
    out = subprocess.run([sys.executable, "-m", "reachrl.cli", "--help"], capture_output=True, text=True, check=True).stdout
    assert "demo" in out and "experiment" in out and "--out" in out
    out = subprocess.run(
        [sys.executable, "-m", "reachrl.cli", "experiment", "--help"], capture_output=True, text=True, check=True
    ).stdout
    for name in ["fig7", "fig8", "fig9", "fig13", "fig15", "variants", "all", "--quick", "--threads", "--config"]:
        assert name in out


def test_demo_box_solves_and_saves(tmp_path, capsys):
    assert main(["demo", "box", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "solved after" in text
    summary = json.loads((tmp_path / "demo_box.json").read_text())
    assert summary["success"] and summary["trials"] > 1 and summary["final_distance_rad"] < 0.05
    assert (tmp_path / "demo_box.png").stat().st_size > 10_000
    saved = LearningResult.load(tmp_path / "demo_box.npz")
    assert saved.trials == summary["trials"] and saved.success


@pytest.mark.parametrize(
    "text, message",
    [
        ("[nac]\nwhat = 1\n", "unknown key"),
        ("[nac]\nh = 'five'\n", "positive integer"),
        ("[nac]\nsuccess_distance = -1.0\n", "NACConfig.success_distance"),
    ],
)
def test_bad_configs_exit_nonzero_with_a_message(tmp_path, capsys, text, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    assert main(["demo", "box", "--config", str(cfg), "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


def test_missing_config_and_wrong_task(tmp_path, capsys):
    assert main(["demo", "box", "--config", str(tmp_path / "none.toml")]) == 2
    assert "no config file" in capsys.readouterr().err
    cfg = tmp_path / "chess.toml"
    cfg.write_text('task = "chess"\n')
    assert main(["experiment", "fig7", "--config", str(cfg), "--out", str(tmp_path / "x")]) == 2
    assert "chess" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["experiment", "fig7", "--runs", "0"])


def test_experiment_writes_results_and_resumes(tmp_path, capsys):
    out = tmp_path / "fig8"
    args = ["experiment", "fig8", "--quick", "--out", str(out), "--no-progress", "--runs", "2"]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["experiment"] == "fig8" and summary["valid_positions"] > 0
    assert (out / "fig8.png").exists() and (out / "fig8.pdf").exists() and (out / "data.npz").exists()
    runs = sorted((out / "runs").glob("*.npz"))
    assert len(runs) == 2 * summary["valid_positions"]
    # an interrupted run: some learners' files are missing; the rerun computes only those
    kept = {p: p.stat().st_mtime_ns for p in runs[1:]}
    runs[0].unlink()
    assert main(args) == 0
    assert runs[0].exists()
    assert all(p.stat().st_mtime_ns == t for p, t in kept.items())
    again = json.loads((out / "summary.json").read_text())
    assert again["mean_trials"] == summary["mean_trials"]
    # a damaged file is named and its learner runs again; the others are read once, as they are
    runs[1].write_bytes(runs[1].read_bytes()[:100])
    with pytest.warns(UserWarning, match=f"{runs[1].name} is not a whole result"):
        assert main(args) == 0
    assert all(p.stat().st_mtime_ns == t for p, t in kept.items() if p != runs[1])
    assert json.loads((out / "summary.json").read_text())["mean_trials"] == summary["mean_trials"]
    # other settings are refused rather than mixed in
    assert main(["experiment", "fig8", "--out", str(out), "--seed", "7", "--no-progress", "--quick"]) == 2
    assert "other settings" in capsys.readouterr().err


def test_results_do_not_depend_on_threads(tmp_path):
    a = experiments.run("fig15", tmp_path / "a", quick=True, threads=1, progress=False, runs=2)
    b = experiments.run("fig15", tmp_path / "b", quick=True, threads=2, progress=False, runs=2)
    assert [p["mean_trials"] for p in a["per_start"]] == [p["mean_trials"] for p in b["per_start"]]
    with np.load(tmp_path / "a" / "data.npz") as za, np.load(tmp_path / "b" / "data.npz") as zb:
        np.testing.assert_array_equal(za["trials"], zb["trials"])


def test_an_experiment_file_without_a_task_configures_the_experiments_task(tmp_path, capsys):
    chess = tmp_path / "chess_override.toml"
    chess.write_text("[nac]\nmax_trials = 40\n")  # no task = "chess": it is the experiment's
    out = tmp_path / "fig13"
    args = ["experiment", "fig13", "--quick", "--runs", "1", "--config", str(chess), "--out", str(out), "--no-progress"]
    assert main(args) == 0
    assert json.loads((out / "summary.json").read_text())["settings"]["nac"]["max_trials"] == 40
    # `all` applies a file to the task it configures and says what runs on defaults
    box = tmp_path / "box_override.toml"
    box.write_text('task = "box"\n[nac]\nmax_trials = 30\n')
    assert (
        main(
            ["experiment", "all", "--quick", "--runs", "1", "--config", str(box), "--out", str(tmp_path / "all"), "--no-progress"]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "configures the box task" in err and "fig13 run on their task's shipped settings" in err


def test_a_command_that_fails_before_any_result_leaves_no_marker(tmp_path, capsys):
    out = tmp_path / "fig7"
    # a seed of 2**64 is refused when the learners start, before any result
    assert main(["experiment", "fig7", "--quick", "--seed", str(2**64), "--out", str(out), "--no-progress"]) == 2
    assert "below 2**64" in capsys.readouterr().err
    assert not (out / "settings.json").exists()
    # the corrected command is not refused as "results of other settings"
    assert main(["experiment", "fig7", "--quick", "--runs", "1", "--out", str(out), "--no-progress"]) == 0
    assert (out / "settings.json").exists()


def test_ctrl_c_in_a_learning_command_says_where_to_resume(tmp_path, capsys):
    from reachrl import Interrupted
    from reachrl.cli.resumable import run_resumably

    def stopped(executor):
        assert executor is None  # no --dask: this machine
        raise Interrupted([None, None])

    assert run_resumably(None, tmp_path, stopped) is None
    err = capsys.readouterr().err
    assert "0 of 2 learners finished" in err and str(tmp_path) in err and "run the same command to resume" in err
    assert run_resumably(None, tmp_path, lambda executor: 7) == 7
