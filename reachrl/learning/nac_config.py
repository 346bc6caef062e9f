"""Every constant of the episodic Natural Actor-Critic (paper section 2.3,
eq 15-32) in one validated value, :class:`NACConfig`, with the defaults of
the Rust core; also the reward kinds its weights are chosen for (eq 16 and
eq 33)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Literal

import numpy as np

from .. import _core
from .._defaults import DEFAULTS, OPTIONS

#: The reward of a task: eq 16 ("reach", the box task) or eq 33 ("forbidden", the chess task).
RewardKind = Literal["reach", "forbidden"]
ExplorationKind = Literal["episode", "step"]
StepRule = Literal["fisher", "plain"]
CriticKind = Literal["component", "joint"]
LearnMode = Literal["ds+rl", "rl"]
StopRule = Literal["distance", "convergence"]

_NAC = DEFAULTS["nac"]
_MAX_WEIGHT: float = DEFAULTS["bounds"]["reward_weight"]
#: The largest window or trial budget: far beyond any run, well inside every integer type.
_MAX_COUNT = 2**31 - 1

#: The type each field of :class:`NACConfig` must have (bool is never a number).
_INTEGER_FIELDS = ("h", "max_trials", "h_r")
_OPTION_FIELDS = ("exploration", "step", "critic", "mode", "stop")


@dataclass(frozen=True)
class NACConfig:
    """Every constant of the learner, with its default.

    The defaults come from the Rust core (the one source); ``docs/design.md``
    gives the reasons for each.

    Attributes
    ----------
    exploration : {"episode", "step"}
        ``episode``: one draw ``eps_k ~ N(0, sigma_scale^2 S_k + sigma_min^2 I)`` per component
        for the whole trial (default). ``step``: eq 15 literally, white noise
        ``N(0, sigma_scale^2 Sigma(t))`` at every step (kept for comparison:
        it does not find ways around obstacles).
    step : {"fisher", "plain"}
        ``fisher``: a step of ``alpha_learn`` exploration standard deviations
        in the Fisher metric, shrinking as ``1 / (1 + j / step_decay)`` with
        the component's update count j (default). ``plain``: eq 30 literally,
        ``theta += alpha_learn * w``.
    critic : {"component", "joint"}
        One critic per GMM component (the paper) or one over all K*s means.
    mode : {"ds+rl", "rl"}
        What the success test rolls out: the dynamical system modulated by
        the current means (the paper's whole system), or the modulation alone.
    stop : {"distance", "convergence"}
        Stop at the first successful test, or when the rewards converge
        (mean ``|R_q - R_{q-tau}|`` over ``tau = 1..h_r`` below ``epsilon_r``).
    sigma_scale : float
        Scale of the exploration covariance (default 1).
    sigma_min : float or None
        Floor of the exploration, rad/s (m/s for a prismatic joint): each
        exploration covariance becomes ``sigma_scale^2 S + sigma_min^2 I``,
        so a robot whose demonstrations barely vary still explores. 0 is the
        paper's exploration, the demonstrations' spread alone (the paper's
        two tasks set it). None (default): 0.1 in ``ds+rl`` mode, 0 in ``rl``
        mode, where the modulation alone must land within ``success_distance`` and the
        floor's noise keeps it from settling.
    alpha_learn : float
        Actor step (default 8): exploration standard deviations (fisher) or a
        plain learning rate.
    step_decay : float
        Update count at which the fisher step has halved (default 100);
        ``math.inf`` keeps it constant.
    beta_f : float
        Forgetting factor of eq 31-32 in (0, 1] (default 0.01).
    h : int
        Window of the gradient-angle test (default 5).
    epsilon : float
        Angle threshold of that test in radians (default 0.1).
    success_distance : float
        The tested path must end this close to the goal in joint space,
        radians (default 0.05; ``hand_tolerance`` adds a test in metres).
    max_trials : int
        Trial budget (default 10 000).
    gamma_d : float
        Discount of the step-exploration basis (eq 25), default 1.
    h_r, epsilon_r : int, float
        Window (in updates, default 20) and threshold (default 5.0) of the
        reward-convergence stop. It watches the noise-free reward of the
        current means, evaluated after every update (the paper's
        ``r_q(xi^s)``); the trials' own rewards carry the exploration noise.
    ds_weight : float or None
        Weight ``w`` of a reward term beyond the paper,
        ``-w * c ||xs_T - xg||`` (``c`` the task's distance weight), for the
        dynamical-system rollout of each trial's command and of the means'
        noise-free evaluation. None (default): 0 with the distance stop (the
        paper's reward) and 1 with the convergence stop, which without it
        optimises the modulation alone and loses the reproduction.
    learn_gamma : bool
        Learn gamma's exponent ``p`` (``gamma(t) = ((T - t)/T)^p``, eq 11:
        2) together with the means (default False): each trial explores
        ``ln p' = ln p + gamma_sigma z``, a critic of its own steps ``ln p``
        like the means' critics, within [0.25, 16]. Needs ``ds+rl`` mode and
        ``ds_weight > 0``: gamma shapes only the dynamical-system path.
    gamma_sigma : float
        The deviation of that exploration of ``ln p`` (default 0.3).
    hand_tolerance : float or None
        With a robot, success also needs the hand within this many metres of
        the goal configuration's hand (None: off, the paper's rule).
    clearance : float or None
        With a robot, success also needs the tested path to have no blocked
        step and to keep at least this many metres from every obstacle, so
        the arm never slides along one (default 0: no blocked step; None:
        off, the paper's rule, which accepts a path that slides along an
        obstacle).
    settle : bool
        Judge success on the tested path brought to rest, as a task file's
        ``trajectory.csv`` exports it (:meth:`DynamicalSystem.settle` with
        its defaults): the joint distance and the hand at the settled end,
        forbidden volumes and clearance over the tail too (default False:
        at the rollout's end ``T``, the paper's rule; task files: True).
    c1, c2, c3 : float or None
        Reward weights (eq 16: c1, c2; eq 33: c1, c2, c3); None takes the task
        kind's default (reach: 1, 100; forbidden: 1, 1000, 1000).
    c4 : float
        Weight of a reward term beyond the paper, ``-c4`` per blocked step of
        the trial's rollout: it steers the learner away from paths that slide
        along an obstacle (default 10; 0 is the paper's reward).
    """

    exploration: ExplorationKind = _NAC["exploration"]
    step: StepRule = _NAC["step"]
    critic: CriticKind = _NAC["critic"]
    mode: LearnMode = _NAC["mode"]
    stop: StopRule = _NAC["stop"]
    sigma_scale: float = _NAC["sigma_scale"]
    sigma_min: float | None = _NAC["sigma_min"]
    alpha_learn: float = _NAC["alpha_learn"]
    step_decay: float = _NAC["step_decay"]
    beta_f: float = _NAC["beta_f"]
    h: int = _NAC["h"]
    epsilon: float = _NAC["epsilon"]
    success_distance: float = _NAC["success_distance"]
    max_trials: int = _NAC["max_trials"]
    gamma_d: float = _NAC["gamma_d"]
    h_r: int = _NAC["h_r"]
    epsilon_r: float = _NAC["epsilon_r"]
    ds_weight: float | None = _NAC["ds_weight"]
    learn_gamma: bool = _NAC["learn_gamma"]
    gamma_sigma: float = _NAC["gamma_sigma"]
    hand_tolerance: float | None = _NAC["hand_tolerance"]
    clearance: float | None = _NAC["clearance"]
    settle: bool = _NAC["settle"]
    c1: float | None = None
    c2: float | None = None
    c3: float | None = None
    c4: float = _NAC["c4"]

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in _OPTION_FIELDS:
                if not isinstance(v, str):
                    raise ValueError(f"NACConfig.{f.name} must be one of {OPTIONS[f.name]}, got {v!r}")
            elif f.name in _INTEGER_FIELDS:
                if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not (1 <= v <= _MAX_COUNT):
                    raise ValueError(f"NACConfig.{f.name} must be a positive integer of at most {_MAX_COUNT}, got {v!r}")
            elif f.name in ("learn_gamma", "settle"):
                if not isinstance(v, (bool, np.bool_)):
                    raise ValueError(f"NACConfig.{f.name} must be True or False, got {v!r}")
            elif f.name in ("hand_tolerance", "clearance", "ds_weight", "sigma_min"):
                if v is not None and not _is_number(v):
                    raise ValueError(f"NACConfig.{f.name} must be a number of metres or None, got {v!r}")
            elif f.name in ("c1", "c2", "c3", "c4"):
                if v is not None and (not _is_number(v) or not (math.isfinite(v) and v >= 0)):
                    raise ValueError(f"NACConfig.{f.name} must be a non-negative number or None, got {v!r}")
                if v is not None and v > _MAX_WEIGHT:
                    raise ValueError(
                        f"NACConfig.{f.name} must be at most {_MAX_WEIGHT:g} (with the fisher step only the weights' "
                        f"ratios matter; larger ones overflow the critic), got {v!r}"
                    )
            elif not _is_number(v):
                raise ValueError(f"NACConfig.{f.name} must be a number, got {v!r}")
        try:
            core = self._make_core()
        except ValueError as exc:
            raise ValueError(f"NACConfig.{exc}") from None
        object.__setattr__(self, "_native", core)

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        return (NACConfig, tuple(getattr(self, f.name) for f in fields(self)))

    def replace(self, **changes: Any) -> NACConfig:
        """A copy with some fields changed (validated)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (for TOML, JSON and :meth:`from_dict`)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> NACConfig:
        """From a mapping (a TOML table); unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown NACConfig key(s) {unknown}; known: {sorted(known)}")
        return cls(**data)

    def weights(self, reward: RewardKind) -> tuple[float, float, float]:
        """Reward weights (c1, c2, c3) for a task of kind ``reward``."""
        default = DEFAULTS["reward"][reward]
        c = (self.c1, self.c2, self.c3)
        return (
            float(default[0] if c[0] is None else c[0]),
            float(default[1] if c[1] is None else c[1]),
            float(default[2] if c[2] is None else c[2]),
        )

    def _make_core(self) -> _core.NacConfig:
        return _core.NacConfig(
            exploration=self.exploration,
            step=self.step,
            critic=self.critic,
            mode=self.mode,
            stop=self.stop,
            sigma_scale=float(self.sigma_scale),
            sigma_min=None if self.sigma_min is None else float(self.sigma_min),
            alpha_learn=float(self.alpha_learn),
            step_decay=float(self.step_decay),
            beta_f=float(self.beta_f),
            h=int(self.h),
            epsilon=float(self.epsilon),
            success_distance=float(self.success_distance),
            max_trials=int(self.max_trials),
            gamma_d=float(self.gamma_d),
            h_r=int(self.h_r),
            epsilon_r=float(self.epsilon_r),
            hand_tolerance=None if self.hand_tolerance is None else float(self.hand_tolerance),
            clearance=None if self.clearance is None else float(self.clearance),
            settle=bool(self.settle),
            ds_weight=None if self.ds_weight is None else float(self.ds_weight),
            learn_gamma=bool(self.learn_gamma),
            gamma_sigma=float(self.gamma_sigma),
        )

    def _core(self) -> _core.NacConfig:
        native: _core.NacConfig = self.__dict__["_native"]
        return native


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
