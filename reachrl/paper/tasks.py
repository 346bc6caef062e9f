"""The paper's two tasks on the HOAP-3 right arm (section 3), as
ready-made :class:`~reachrl.learning.task.Task` objects, with the synthetic
demonstrations they learn from.

All positions are in the robot's base frame, the chest: x forward, y left,
z up, origin between the shoulders at shoulder height; the right shoulder is
at (0, -0.111, 0). Always in the scene: the table (top at z = -0.22) and the
torso, both blocking.

Box task: put an object into a box. The target box (8 x 8 x 5 cm) stands
on the table at (0.19, -0.15); the hand target is 3 cm above its top. The
demonstrations rise from the start (0.080, -0.240, -0.172) and come down
into the box from above. A thin plate (1 x 6 x 2 cm) stands across the
unlearned dynamical-system hand path at 35 % of its arc length, its thin
axis along the path.

Chess task: grasp a queen at (0.17, -0.125) on the table, hand target 6 cm
above its foot. A forbidden volume (tested on the hand point, not blocking)
surrounds it with three 2 cm walls up to 3 cm above the target, open at the
front and the top. Half the demonstrations approach horizontally through the
front opening, half rise and come down from above.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .._arrays import Float
from ..imitation.demos import Demonstrations
from ..imitation.gmr import GMR
from ..learning.task import Task
from ..world.ds import DynamicalSystem
from ..world.robot import Robot
from ..world.scene import Box, Scene
from .config import Config, DemoConfig, default_config

# -- the world ----------------------------------------------------------------
TABLE_TOP = -0.22
TABLE = Box(center=(0.20, -0.10, TABLE_TOP - 0.025), size=(0.50, 0.70, 0.05), name="table")
TORSO = Box(center=(-0.01, 0.0, -0.12), size=(0.10, 0.16, 0.28), name="torso")

BOX = Box(center=(0.19, -0.15, -0.195), size=(0.08, 0.08, 0.05), name="box")
BOX_TARGET = np.array([0.19, -0.15, -0.14])
BOX_START = np.array([0.080, -0.240, -0.172])
PLATE_SIZE = (0.01, 0.06, 0.02)
PLATE_ARC_FRACTION = 0.35

QUEEN_FOOT = np.array([0.17, -0.125, TABLE_TOP])
QUEEN_TARGET = np.array([0.17, -0.125, -0.16])
CHESS_FRONT = np.array([0.08, -0.125, -0.16])
WALL_TOP = -0.13


def _wall(name: str, x: tuple[float, float], y: tuple[float, float]) -> Box:
    return Box(
        center=((x[0] + x[1]) / 2, (y[0] + y[1]) / 2, (TABLE_TOP + WALL_TOP) / 2),
        size=(x[1] - x[0], y[1] - y[0], WALL_TOP - TABLE_TOP),
        name=name,
    )


QUEEN_WALLS = (
    _wall("left wall", (0.100, 0.225), (-0.090, -0.070)),
    _wall("right wall", (0.100, 0.225), (-0.180, -0.160)),
    _wall("back wall", (0.205, 0.225), (-0.180, -0.070)),
)

# The posture toward which IK resolves the 4-DOF arm's redundancy (upper arm
# down and a little out, elbow bent), so demonstrations, starts and goals all
# lie on one branch and no demonstration swings through a near-singularity.
REST_POSTURE = np.radians([80.0, -30.0, 0.0, -90.0])
DEFAULT_DEMOS = DemoConfig()


# -- minimum-jerk hand paths -------------------------------------------------
def min_jerk(u: Float) -> Float:
    """``10u^3 - 15u^4 + 6u^5``: 0 to 1 with zero velocity and acceleration at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u**2)


def bump(tau: Float, peak: float) -> Float:
    """A smooth 0 -> 1 -> 0 profile peaking at ``peak``, made of two
    minimum-jerk halves (continuous to the second derivative)."""
    return np.where(tau <= peak, min_jerk(tau / peak), 1.0 - min_jerk((tau - peak) / (1.0 - peak)))


def hand_path(start: Float, target: Float, lift: float, peak: float, n: int, descent: float = 0.0) -> Float:
    """A reaching hand path of ``n`` samples: minimum-jerk progress from
    ``start`` to ``target``, raised by ``lift`` metres at ``peak`` (fraction
    of the movement). With ``descent`` > 0 the horizontal motion ends that
    fraction early, so the hand comes down onto the target from above."""
    tau = np.linspace(0.0, 1.0, n)
    horizontal = min_jerk(tau / (1.0 - descent)) if descent > 0 else min_jerk(tau)
    path = start + np.outer(horizontal, target - start)
    path[:, 2] = start[2] + (target[2] - start[2]) * min_jerk(tau) + lift * bump(tau, peak)
    return path


def over_path(start: Float, target: Float, height: float, via_time: float, n: int) -> Float:
    """A hand path of ``n`` samples that comes down onto ``target`` from
    above: minimum-jerk to the point ``height`` metres above the target by
    ``via_time`` (fraction of the movement), rising while it moves forward,
    then a minimum-jerk vertical descent."""
    tau = np.linspace(0.0, 1.0, n)
    via = np.array([target[0], target[1], target[2] + height])
    first = min_jerk(tau / via_time)
    path = start + np.outer(first, via - start)
    late = tau > via_time
    path[late, 2] = via[2] + (target[2] - via[2]) * min_jerk((tau[late] - via_time) / (1.0 - via_time))
    return path


def joint_path(arm: Robot, path: Float, start_q: Float) -> Float:
    """Joint angles along a hand path by posture-resolved IK, each sample
    seeded with the previous one, so the arm moves smoothly on one branch."""
    q = np.asarray(start_q, dtype=float)
    out = np.empty((len(path), arm.dof))
    for n, p in enumerate(path):
        res = arm.ik_posture(p, q, REST_POSTURE, max_iterations=50)
        if res.residual > 1e-5:
            raise ValueError(f"demonstration hand path leaves the arm's workspace at sample {n}: {p}")
        q = res.q
        out[n] = q
    return out


def ik_free(arm: Robot, target: Float, scene: Scene, seed: Float = REST_POSTURE) -> Float:
    """Collision-aware IK on the demonstrations' branch: the posture-resolved
    solution reaching ``target`` from ``seed`` if its links are clear of the
    scene; otherwise, of the solutions from a deterministic set of seeds over
    the joint ranges, the collision-free one nearest to it."""
    lim = arm.joint_limits
    first = arm.ik_posture(target, np.clip(seed, lim[:, 0], lim[:, 1]), REST_POSTURE, max_iterations=3000)
    if first.reached and not arm.in_collision(first.q, scene):
        return first.q
    rng = np.random.default_rng(12345)
    best = None
    for q0 in rng.uniform(lim[:, 0], lim[:, 1], size=(256, arm.dof)):
        res = arm.ik(target, q0=q0, tolerance=1e-7, restarts=0)
        if res.reached and not arm.in_collision(res.q, scene):
            dist = np.linalg.norm(res.q - first.q)
            if best is None or dist < best[0]:
                best = (dist, res.q)
    if best is None:
        raise ValueError(f"no collision-free configuration reaches {np.round(target, 4).tolist()}")
    return best[1]


# -- demonstrations ------------------------------------------------------------
def _durations(cfg: DemoConfig, rng: np.random.Generator) -> Float:
    return cfg.duration * (1.0 + cfg.duration_jitter * rng.uniform(-1, 1, cfg.count))


@lru_cache(maxsize=8)
def box_demonstrations(cfg: DemoConfig = DEFAULT_DEMOS) -> Demonstrations:
    """Seeded kinesthetic-like demonstrations of the box task: the hand rises
    6-9 cm and comes down into the box from above, with variation in start,
    target, via point, duration and speed."""
    arm = Robot.hoap3()
    rng = np.random.default_rng(cfg.seed)
    demos = []
    for T in _durations(cfg, rng):
        n = int(round(T / cfg.dt)) + 1
        start = BOX_START + rng.normal(scale=0.004, size=3)
        target = BOX_TARGET + rng.normal(scale=0.002, size=3)
        path = hand_path(
            start, target, lift=rng.uniform(0.06, 0.09), peak=rng.uniform(0.40, 0.55), n=n, descent=rng.uniform(0.12, 0.2)
        )
        demos.append(joint_path(arm, path, ik_free(arm, start, Scene([TABLE, TORSO]))))
    return Demonstrations(demos, cfg.dt, arm.joint_names)


@lru_cache(maxsize=8)
def chess_demonstrations(cfg: DemoConfig = DEFAULT_DEMOS) -> Demonstrations:
    """Seeded demonstrations of the chess task from about (0.08, -0.125,
    -0.16): half come horizontally through the front opening, half rise
    6-9 cm while moving forward and come down onto the queen from above (the
    hand cannot rise where it starts: it is near the arm's shortest reach)."""
    arm = Robot.hoap3()
    rng = np.random.default_rng(cfg.seed)
    demos = []
    for i, T in enumerate(_durations(cfg, rng)):
        n = int(round(T / cfg.dt)) + 1
        start = CHESS_FRONT + rng.normal(scale=[0.004, 0.004, 0.003])
        target = QUEEN_TARGET + rng.normal(scale=0.002, size=3)
        if i % 2 == 0:
            path = hand_path(start, target, lift=rng.uniform(0.0, 0.01), peak=0.5, n=n)
        else:
            path = over_path(start, target, height=rng.uniform(0.06, 0.09), via_time=rng.uniform(0.6, 0.75), n=n)
        demos.append(joint_path(arm, path, ik_free(arm, start, Scene([TABLE, TORSO]))))
    return Demonstrations(demos, cfg.dt, arm.joint_names)


# -- tasks ---------------------------------------------------------------------
@dataclass(frozen=True)
class _Model:
    """What every task of one configuration shares."""

    robot: Robot
    demos: Demonstrations
    gmr: GMR
    ds: DynamicalSystem
    goal: Float


@lru_cache(maxsize=8)
def _model(cfg: Config) -> _Model:
    arm = Robot.hoap3()
    if cfg.task == "box":
        demos, target, scene = box_demonstrations(cfg.demonstrations), BOX_TARGET, Scene([TABLE, TORSO, BOX])
    else:
        demos, target, scene = chess_demonstrations(cfg.demonstrations), QUEEN_TARGET, Scene([TABLE, TORSO])
    d = cfg.demonstrations
    gmr = GMR(n_components=d.n_components, reg_covar=d.reg_covar, random_state=d.seed).fit(demos)
    ds = DynamicalSystem(
        alpha=cfg.ds.alpha,
        beta=cfg.ds.beta,
        dt=d.dt,
        duration=demos.mean_duration,
        robot=arm,
        contact=cfg.ds.contact,
        gamma_power=cfg.ds.gamma_power,
    )
    goal = ik_free(arm, target, scene, seed=demos.mean_goal())
    return _Model(arm, demos, gmr, ds, goal)


def unlearned_hand_path(cfg: Config, start_q: Float, scene: Scene) -> Float:
    """The hand path of the dynamical system modulated by the demonstrated
    means (trial 1), from ``start_q`` in ``scene``."""
    m = _model(cfg)
    basis = m.gmr.modulation_basis(m.ds.times)
    traj = m.ds.rollout(start_q, m.goal, basis.modulation(), robot=m.robot, scene=scene)
    return m.robot.hand_position(traj.positions)


@lru_cache(maxsize=8)
def default_plate(cfg: Config | None = None) -> Box:
    """The plate across the unlearned hand path from the default start at
    35 % of its arc length, thin axis along the path."""
    cfg = default_config("box") if cfg is None else cfg
    m = _model(cfg)
    scene = Scene([TABLE, TORSO, BOX])
    hand = unlearned_hand_path(cfg, ik_free(m.robot, BOX_START, scene, seed=m.demos.mean_start()), scene)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(hand, axis=0), axis=1))]
    i = int(np.searchsorted(arc, PLATE_ARC_FRACTION * arc[-1]))
    centre = hand[i - 1] + (hand[i] - hand[i - 1]) * (PLATE_ARC_FRACTION * arc[-1] - arc[i - 1]) / (arc[i] - arc[i - 1])
    along = hand[min(i + 1, len(hand) - 1)] - hand[i - 1]
    yaw = float(np.arctan2(along[1], along[0]))
    return Box(center=tuple(np.round(centre, 6)), size=PLATE_SIZE, rpy=(0.0, 0.0, yaw), name="plate")


def box_scene(obstacle: Box | None = None, cfg: Config | None = None) -> Scene:
    """Table, torso, target box and the plate (default: :func:`default_plate`)."""
    return Scene([TABLE, TORSO, BOX, default_plate(cfg) if obstacle is None else obstacle])


def chess_scene() -> Scene:
    """Table and torso block; the queen's walls are forbidden to the hand."""
    return Scene([TABLE, TORSO], forbidden=QUEEN_WALLS)


def box_task(start: Float | None = None, obstacle: Box | None = None, config: Config | None = None) -> Task:
    """The box task from hand position ``start`` (default (0.080, -0.240,
    -0.172)) with ``obstacle`` (default: the plate across the unlearned path)."""
    cfg = default_config("box") if config is None else config
    if cfg.task != "box":
        raise ValueError(f"box_task needs a box config, got task {cfg.task!r}")
    m = _model(cfg)
    scene = box_scene(obstacle, cfg)
    hand = BOX_START if start is None else np.asarray(start, dtype=float)
    start_q = ik_free(m.robot, hand, scene, seed=m.demos.mean_start())
    basis = m.gmr.modulation_basis(m.ds.times)
    return Task(basis, start_q, m.goal, m.ds, m.robot, scene, reward="reach", name="box")


def chess_task(start: Float | None = None, config: Config | None = None) -> Task:
    """The chess task from hand position ``start`` (default: in front of the
    queen, (0.08, -0.125, -0.16))."""
    cfg = default_config("chess") if config is None else config
    if cfg.task != "chess":
        raise ValueError(f"chess_task needs a chess config, got task {cfg.task!r}")
    m = _model(cfg)
    scene = chess_scene()
    hand = CHESS_FRONT if start is None else np.asarray(start, dtype=float)
    start_q = ik_free(m.robot, hand, scene, seed=m.demos.mean_start())
    basis = m.gmr.modulation_basis(m.ds.times)
    return Task(basis, start_q, m.goal, m.ds, m.robot, scene, reward="forbidden", name="chess")


def box_starts(n: int = 23) -> Float:
    """Hand starts of the box sweep (Figs 9-11, 15): a vertical line at
    x = 0.080, y = -0.240 from z = -0.195 (start 1) to -0.085 (start n)."""
    z = np.linspace(-0.195, -0.085, n)
    return np.column_stack([np.full(n, 0.080), np.full(n, -0.240), z])


def chess_starts(n: int = 23) -> Float:
    """Hand starts of the chess sweep (Figs 12-14): a horizontal line at
    x = 0.079, z = -0.161 from y = -0.010 (start 1, left of the queen) to
    y = -0.250 (start n, right)."""
    y = np.linspace(-0.010, -0.250, n)
    return np.column_stack([np.full(n, 0.079), y, np.full(n, -0.161)])


def demonstrations(cfg: Config) -> Demonstrations:
    """The demonstrations a configuration's tasks learn from."""
    return _model(cfg).demos


def gmr_model(cfg: Config) -> GMR:
    """The GMR fitted to those demonstrations."""
    return _model(cfg).gmr
