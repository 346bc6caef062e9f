"""Shared fixtures; the problems themselves are in ``problems.py``."""

import os
import sys
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("ci", max_examples=150, print_blob=True)
settings.register_profile("fuzz", max_examples=100_000, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

sys.path.insert(0, str(Path(__file__).parent))

from problems import blocked_reach_task  # noqa: E402

from reachrl import Task  # noqa: E402


@pytest.fixture(scope="session")
def blocked_reach() -> Task:
    return blocked_reach_task()


@pytest.fixture(scope="session", autouse=True)
def model_store(tmp_path_factory):
    """Fitted models are kept in a store of this session's own (subprocesses
    inherit it), so no test reads a model an earlier run left in the user's
    cache."""
    os.environ["REACHRL_CACHE"] = str(tmp_path_factory.mktemp("reachrl-cache"))
    yield Path(os.environ["REACHRL_CACHE"])
