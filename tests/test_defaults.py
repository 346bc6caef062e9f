"""One source for every default and option name: the Rust core. The Python
classes, the shipped TOML files and the bindings must agree with it, so
this file fails when a default or an option is changed in one language only."""

import inspect
import tomllib
import typing
from dataclasses import fields
from importlib import resources

import pytest

import reachrl
from reachrl import _core
from reachrl.imitation import gmr
from reachrl.learning import nac_config as nac
from reachrl.learning.nac_config import RewardKind
from reachrl.paper import config
from reachrl.paper.config import DemoConfig, DSConfig, default_config
from reachrl.world import ds

CORE = _core.defaults()
OPTIONS = _core.options()


def test_learner_defaults_are_the_cores():
    python = {f.name: f.default for f in fields(reachrl.NACConfig) if f.name not in ("c1", "c2", "c3")}
    assert python == CORE["nac"]


def test_reward_weights_default_to_the_cores():
    cfg = reachrl.NACConfig()
    for kind in OPTIONS["reward"]:
        assert list(cfg.weights(kind)) == CORE["reward"][kind]


@pytest.mark.parametrize(
    "alias, option",
    [
        (nac.ExplorationKind, "exploration"),
        (nac.StepRule, "step"),
        (nac.CriticKind, "critic"),
        (nac.LearnMode, "mode"),
        (nac.StopRule, "stop"),
        (RewardKind, "reward"),
        (ds.ContactModel, "contact"),
        (ds.Mode, "rollout_mode"),
    ],
)
def test_typed_options_list_the_cores_names(alias, option):
    assert list(typing.get_args(alias)) == OPTIONS[option]


def test_every_option_default_is_the_first_option():
    for name in ("exploration", "step", "critic", "mode", "stop"):
        assert CORE["nac"][name] == OPTIONS[name][0]
    assert CORE["ds"]["contact"] == OPTIONS["contact"][0]


def test_dynamical_system_defaults_are_the_cores():
    sig = inspect.signature(reachrl.DynamicalSystem)
    for name in ("alpha", "beta", "dt", "duration", "contact"):
        assert sig.parameters[name].default == CORE["ds"][name]
    d, c = DSConfig(), DemoConfig()
    assert (d.alpha, d.beta, d.contact) == (CORE["ds"]["alpha"], CORE["ds"]["beta"], CORE["ds"]["contact"])
    assert (c.dt, c.duration) == (CORE["ds"]["dt"], CORE["ds"]["duration"])


def test_ik_defaults_are_the_cores():
    ik = inspect.signature(reachrl.Robot.ik).parameters
    for name, value in CORE["ik"].items():
        assert ik[name].default == value
    posture = inspect.signature(reachrl.Robot.ik_posture).parameters
    for name, value in CORE["ik_posture"].items():
        assert posture[name].default == value


def test_regression_floor_has_one_default():
    assert inspect.signature(reachrl.GMR).parameters["reg_covar"].default == gmr.REG_COVAR == DemoConfig().reg_covar


@pytest.mark.parametrize("task", ["box", "chess"])
def test_shipped_toml_files_hold_only_what_a_task_changes(task):
    data = tomllib.loads(resources.files("reachrl").joinpath("configs", f"{task}.toml").read_text())
    base = config.Config(task=task)
    for section, table in data.items():
        if not isinstance(table, dict):
            continue
        defaults = getattr(base, section)
        for key, value in table.items():
            value = None if value is False else value  # false switches a success test off
            assert getattr(defaults, key) != value, f"[{section}] {key} = {value!r} repeats the default"
    assert default_config(task).task == task


def test_the_package_exports_what_it_lists_and_loads_lazily():
    import subprocess
    import sys

    assert sorted(reachrl.__all__) == sorted(reachrl._HOME)
    for name in reachrl.__all__:
        assert getattr(reachrl, name).__module__.startswith("reachrl")
    # the command line's help loads none of the heavy libraries
    code = "import sys, reachrl.cli; print(sorted(m for m in ('numpy', 'sklearn', 'matplotlib', 'scipy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
