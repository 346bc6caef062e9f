"""Learning (paper section 2.3 and beyond): the task a learner solves, the
learners (the episodic Natural Actor-Critic, and PI-BB, PoWER and CMA-ES
over the same means), the one entry that chooses method and executor, the
results, and the store that keeps them as they finish.

Layers inside, from the bottom: ``nac_config`` and ``task``; ``result``;
``nac``, ``policy_search`` and ``distributed``; ``entry``; ``run_store``.
"""

from .entry import learn, learn_many
from .nac_config import NACConfig
from .result import Interrupted, LearningResult
from .task import Task

__all__ = ["Interrupted", "LearningResult", "NACConfig", "Task", "learn", "learn_many"]
