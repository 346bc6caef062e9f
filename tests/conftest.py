"""Shared fixtures; the problems themselves are in ``problems.py``."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from problems import blocked_reach_task  # noqa: E402

from reachrl import Task  # noqa: E402


@pytest.fixture(scope="session")
def blocked_reach() -> Task:
    return blocked_reach_task()
