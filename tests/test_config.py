"""TOML configuration: the shipped task files and validation of every field."""

import math

import pytest

from reachrl.paper.config import ConfigError, default_config, load_config


def test_shipped_configs_hold_the_paper_tasks_settings():
    box = default_config("box")
    assert box.task == "box" and box.demonstrations.n_components == 6 and box.demonstrations.reg_covar == 1e-5
    assert (box.ds.alpha, box.ds.beta, box.ds.contact) == (16.0, 4.0, "slide")
    n = box.nac
    assert (n.exploration, n.step, n.sigma_scale, n.alpha_learn, n.step_decay, n.beta_f, n.h, n.epsilon, n.success_distance) == (
        "episode",
        "fisher",
        1.0,
        8.0,
        100.0,
        0.01,
        5,
        0.1,
        0.05,
    )
    assert (n.weights("reach"), n.max_trials) == ((1.0, 100.0, 0.0), 10_000)
    chess = default_config("chess")
    assert chess.nac.weights("forbidden") == (1.0, 1000.0, 1000.0)
    assert math.isinf(chess.nac.step_decay)


def write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


def test_a_file_overrides_defaults(tmp_path):
    cfg = load_config(write(tmp_path, 'task = "box"\n[nac]\nmode = "rl"\n[experiment]\nruns = 3\n'))
    assert cfg.nac.mode == "rl" and cfg.experiment.runs == 3 and cfg.nac.alpha_learn == 8.0


@pytest.mark.parametrize(
    "text, message",
    [
        ("[nac]\nalpha = 1.0\n", "unknown key"),
        ("[wat]\nx = 1\n", "unknown table"),
        ("[nac]\nh = 2.5\n", "positive integer"),
        ("[nac]\nbeta_f = 0.0\n", "beta_f"),
        ("[nac]\nexploration = 'white'\n", "exploration"),
        ("[ds]\nalpha = 'fast'\n", "must be float"),
        ("[ds]\ncontact = 'bounce'\n", "contact"),
        ("[demonstrations]\ncount = 1\n", "count"),
        ("[demonstrations]\ndt = -0.1\n", "dt"),
        ("[experiment]\nruns = 0\n", "runs"),
        ("task = 'golf'\n", "task"),
        ("[nac\n", "not valid TOML"),
    ],
)
def test_bad_configs_name_the_problem(tmp_path, text, message):
    with pytest.raises(ConfigError, match=message):
        load_config(write(tmp_path, text))


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "none.toml")


def test_a_switch_is_a_toml_boolean(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[nac]\nlearn_gamma = true\nds_weight = 1.0\n")
    assert load_config(path).nac.learn_gamma is True
    path.write_text("[nac]\nh = true\n")
    with pytest.raises(ConfigError, match="h must be an integer, got True"):
        load_config(path)
