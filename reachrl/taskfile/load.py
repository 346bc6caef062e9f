"""A user's whole problem in one TOML file: the robot, the demonstrations,
the model, the task, the scene and the learner's settings. Paths are relative
to the file. ::

    [robot]              # urdf; base_link, tip_link, tip_offset, package_dirs,
                         # ignore_meshes, self_collision; fixed_joints = {...}:
                         # the held values of joints off the chain (a gripper's)
    [demonstrations]     # file: CSV (columns demo, t, one per joint named as in
                         # the URDF, any order; or x, y, z[, qx, qy, qz, qw] hand
                         # poses), npz, a ROS bag, a ROS 2 bag folder, a folder
                         # or list of bags; topic, pause, windows (bags); dt;
                         # trim, rest_speed, max_gap, max_end_spread; rest_posture
    [model]              # n_components (an int, or "bic" with bic_range),
                         # reg_covar, init, seed
    [task]               # start, goal: joint vectors, "demonstrations", or hand
                         # poses { position = [...], orientation = [qx, qy, qz, qw] };
                         # reward = "reach" | "forbidden"; duration; name
    [ds]                 # alpha, beta, contact
    [[scene.obstacles]]  # type = "box" | "sphere" | "cylinder" | "capsule";
                         # center; size | radius, length; rpy; name
    [[scene.forbidden]]  # the same shapes, tested on the hand point
    [learning]           # any NACConfig field; learners, threads, seed;
                         # method = "nac" | "pibb" | "power" | "cmaes"
    [learning.pibb]      # the method's settings (PIBBConfig, PoWERConfig, CMAESConfig)

:func:`load_task` reads it into a :class:`TaskSetup`, the ``reachrl check``
and ``reachrl learn`` commands' input. Every error names the file, the
table and the key, and says what was expected.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from .._arrays import Float
from ..imitation.demos import Demonstrations
from ..imitation.gmr import GMR, REG_COVAR
from ..imitation.recording import Recording, ResampleOptions
from ..learning.nac_config import NACConfig, RewardKind
from ..learning.policy_search import MethodConfig
from ..learning.task import Task
from ..settings.toml import ConfigError, DSConfig, build_table, nac_table, read_toml
from ..world.ds import DynamicalSystem
from ..world.robot import Robot
from ..world.scene import Box, Capsule, Cylinder, Scene, Shape, Sphere
from .model_store import load_model, model_key, store_model
from .tables import Table, TaskFileError

#: The tables a task file may have.
TABLES = ("robot", "demonstrations", "model", "task", "ds", "scene", "learning")
#: How many learners ``reachrl learn`` runs unless ``[learning] learners`` says.
DEFAULT_LEARNERS = 8
#: The most mixture components a model may have: each costs EM a pass over
#: every sample, and a reaching movement needs a handful (the paper: 6).
MAX_COMPONENTS = 30
#: A task file's success test at the hand, metres, unless ``[learning]
#: hand_tolerance`` says otherwise (``false``: joint space only, the paper's
#: test). 5 mm: on the arm7 example it keeps 8 of 8 learners and moves the
#: median from 45 to 45.5 trials, where the joint test alone lets hands end
#: up to 10.3 mm away (docs/design.md, "Task files").
HAND_TOLERANCE = 0.005
#: A task file's acceleration limit, unless ``[ds] acceleration_limit`` says:
#: this many times the demonstrations' largest joint acceleration (one bound
#: for every joint; docs/design.md, "Movements a robot can follow").
ACCELERATION_FACTOR = 3.0
#: The candidate numbers of components of ``n_components = "bic"``.
DEFAULT_BIC_RANGE = (2, 10)
#: The keys of each shape type in ``[[scene.obstacles]]`` and ``[[scene.forbidden]]``.
SHAPE_KEYS = {
    "box": ("center", "size", "rpy"),
    "sphere": ("center", "radius"),
    "cylinder": ("center", "radius", "length", "rpy"),
    "capsule": ("center", "radius", "length", "rpy"),
}


@dataclass(frozen=True)
class TaskSetup:
    """Everything a task file describes, ready to learn.

    Attributes
    ----------
    path : Path
        The task file.
    task : Task
        The learning problem (robot, scene, model tables, start, goal).
    config : NACConfig
        The learner's settings (``[learning]`` over the package's defaults).
    demonstrations : Demonstrations
        As read from the demonstrations file.
    model : GMR
        The model fitted to them.
    learners : int
        How many learners to run (``[learning] learners``).
    threads : int or None
        Worker threads (None: all cores).
    seed : int
        The learners' seed.
    settings : dict
        The file's tables with paths made absolute: what the results record.
    method : str
        The learner (``[learning] method``: "nac", "pibb", "power" or "cmaes").
    method_settings : PIBBConfig, PoWERConfig, CMAESConfig or None
        A black-box method's ``[learning.<method>]`` table.
    """

    path: Path
    task: Task
    config: NACConfig
    demonstrations: Demonstrations
    model: GMR
    learners: int
    threads: int | None
    seed: int
    settings: dict[str, Any]
    method: str = "nac"
    method_settings: MethodConfig | None = None

    @property
    def joint_names(self) -> list[str]:
        """The robot's joint names, as the URDF gives them."""
        assert self.task.robot is not None
        return self.task.robot.joint_names


def _robot(t: Table) -> Robot:
    urdf = t.existing("urdf", t.path("urdf"), "URDF file")
    dirs = t.get("package_dirs", list, [])
    if not all(isinstance(d, str) for d in dirs):
        raise t.error("package_dirs", f"expected a list of folder names, got {dirs!r}")
    package_dirs = [t.existing("package_dirs", (t.file.parent / d).resolve(), "folder") for d in dirs]
    offset = t.vector("tip_offset", 3, (0.0, 0.0, 0.0), " (metres, in the tip link's frame)")
    held = t.get("fixed_joints", dict, {})
    bad = [k for k, v in held.items() if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v))]
    if bad:
        raise t.error("fixed_joints", f"expected a table of joint = value (rad or m), got {bad[0]} = {held[bad[0]]!r}")
    try:
        robot = Robot.from_urdf(
            urdf,
            base_link=t.get("base_link", str),
            tip_link=t.get("tip_link", str),
            tip_offset=tuple(float(v) for v in offset),
            ignore_meshes=t.get("ignore_meshes", bool, False),
            package_dirs=package_dirs,
            self_collision=t.get("self_collision", bool, False),
            fixed_joints={k: float(v) for k, v in held.items()},
        )
    except ValueError as exc:  # URDFError included
        raise t.error("urdf", str(exc)) from None
    t.finish()
    return robot


def _demonstration_files(t: Table) -> list[Path]:
    value = t.raw("file") if t.has("file") else None
    if isinstance(value, str):
        names = [value]
    elif isinstance(value, list) and value and all(isinstance(v, str) for v in value):
        names = value
    else:
        raise t.error("file", f"expected a file name or a list of bags, got {value!r}")
    paths = [(Path(n) if Path(n).is_absolute() else t.file.parent / n).resolve() for n in names]
    for p in paths:
        t.existing("file", p, "demonstration file or bag")
    return paths


def _recording_options(t: Table, default_dt: float) -> ResampleOptions:
    d = ResampleOptions()
    try:
        return ResampleOptions(
            dt=t.positive("dt", default_dt),
            rest_speed=t.positive("rest_speed", d.rest_speed),
            max_gap=t.positive("max_gap", d.max_gap),
            max_end_spread=t.positive("max_end_spread", d.max_end_spread),
        )
    except ValueError as exc:
        raise t.error("max_gap", str(exc)) from None


@dataclass(frozen=True)
class DemoSource:
    """Where a task's demonstrations came from and how they were made uniform.

    Attributes
    ----------
    recording : Recording
        As read (joint space; hand poses already through IK).
    demonstrations : Demonstrations
        As the model is fitted on.
    dt : float
        The reproduction's step.
    how : str
        In words: used as they are, or resampled (and trimmed).
    """

    recording: Recording
    demonstrations: Demonstrations
    dt: float
    how: str


def _demonstrations(t: Table, robot: Robot) -> DemoSource:
    """The ``[demonstrations]`` table: a CSV of joint angles (used as it is
    when sampled at one step, else resampled as a recording), a CSV of hand
    poses (turned into joint angles by IK), an npz, or ROS bags."""
    from ..recordings import rosbag

    files = _demonstration_files(t)
    bag = all(rosbag.is_bag(f) or f.is_dir() for f in files)
    if len(files) > 1 and not bag:
        raise t.error("file", "a list of files must be ROS bags (one demonstration a bag)")
    file = files[0]
    if not bag and file.suffix not in (".csv", ".npz"):
        raise t.error(
            "file", f"expected a .csv or .npz file or a ROS bag (.bag, or a folder with metadata.yaml), got {file.name!r}"
        )
    for key in ("topic", "pause", "windows"):
        if t.has(key) and not bag:
            raise t.error(key, "only for demonstrations from ROS bags")
    limits = robot.joint_limits
    try:
        if bag:
            topic = t.get("topic", str, rosbag.DEFAULT_TOPIC)
            windows = t.get("windows", list)
            if windows is not None and not all(
                isinstance(w, list) and len(w) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in w)
                for w in windows
            ):
                raise t.error("windows", f"expected a list of [start, end] pairs of seconds, got {windows!r}")
            opts = _recording_options(t, ResampleOptions().dt)
            pause = t.positive("pause", rosbag.DEFAULT_PAUSE)
            rec = rosbag.read_bags(files, topic, robot.joint_names, pause, windows, opts.rest_speed, opts.dt)
        elif file.suffix == ".npz":
            demos = Demonstrations.load(file)
            if sorted(demos.joint_names) != sorted(robot.joint_names):
                raise t.error(
                    "file",
                    f"{file.name} has the joints {demos.joint_names}, but the robot's chain has {robot.joint_names} "
                    "(name them as the URDF names the joints)",
                )
            order = [demos.joint_names.index(n) for n in robot.joint_names]
            rec = Recording.from_arrays(
                [np.arange(len(q)) * demos.dt for q in demos.trajectories],
                [q[:, order] for q in demos.trajectories],
                robot.joint_names,
                str(file),
            )
        else:
            from ..recordings import hand_poses

            if hand_poses.is_pose_csv(file):
                rest = (
                    t.vector("rest_posture", robot.dof, None, f" (one angle per joint {robot.joint_names})")
                    if t.has("rest_posture")
                    else None
                )
                rec = hand_poses.joint_recording(robot, hand_poses.read_hand_poses(file), rest=rest)
            else:
                rec = Recording.from_csv(file).select(robot.joint_names)
        # a file sampled at one step is prepared demonstrations, as the
        # paper's: used as it is; anything else is a recording, resampled
        step = None if bag else rec.uniform_step()
        trim = t.get("trim", bool, step is None)
        opts = _recording_options(t, ResampleOptions().dt if step is None else step)
        if step is not None:
            demos = rec.as_demonstrations(limits, opts, trim=trim)
            how = f"used as recorded (one step of {step:.6g} s)"
        else:
            demos = rec.resample(opts, limits, trim=trim)
            how = f"resampled to dt = {opts.dt} s (positions interpolated linearly)"
        if trim:
            how += f", rest trimmed (fastest joint below {opts.rest_speed} rad/s)"
        dt = opts.dt
    except TaskFileError:
        raise
    except ValueError as exc:
        raise t.error("file", str(exc)) from None
    if not bag and t.has("rest_posture") and "rest_posture" not in t.read:
        raise t.error("rest_posture", "only for demonstrations given as hand poses")
    t.finish()
    return DemoSource(rec, demos, dt, how)


def load_demonstrations(path: str | os.PathLike[str]) -> tuple[Robot, DemoSource]:
    """A task file's robot and demonstrations only (``reachrl demos inspect``).

    Raises
    ------
    TaskFileError
    """
    data = read_toml(path, "task file", TaskFileError)
    file = Path(path).resolve()
    for required in ("robot", "demonstrations"):
        if required not in data:
            raise TaskFileError(f"{file}: missing table [{required}]")
    robot = _robot(Table(file, "robot", data["robot"]))
    return robot, _demonstrations(Table(file, "demonstrations", data["demonstrations"]), robot)


#: The keys of ``[ds]`` that bound the executed movement (task files only:
#: the paper's tasks keep the paper's system).
MOTION_KEYS = ("velocity_scale", "acceleration_limit")


def peak_acceleration(demos: Demonstrations) -> float:
    """The largest joint acceleration of the demonstrations, rad/s^2, on their
    own grid (velocities' differences, as the model's velocities are)."""
    return float(max(np.abs(np.gradient(v, demos.dt, axis=0)).max() for v in demos.velocities()))


def _motion_limits(t: Table, robot: Robot, demos: Demonstrations) -> tuple[Float, Float]:
    """``[ds] velocity_scale`` (times the URDF's velocity limits, default 1)
    and ``acceleration_limit`` (rad/s^2: one number, one per joint, or
    "demonstrations": :data:`ACCELERATION_FACTOR` times their peak)."""
    scale = t.positive("velocity_scale", 1.0)
    if scale > 1.0:
        raise t.error("velocity_scale", f"expected a number in (0, 1] (a share of the URDF's limits), got {scale!r}")
    velocity = scale * robot.velocity_limits
    value = t.raw("acceleration_limit") if t.has("acceleration_limit") else "demonstrations"
    if value == "demonstrations":
        peak = peak_acceleration(demos)
        if not peak > 0:
            raise t.error("acceleration_limit", "the demonstrations never accelerate; give a number (rad/s^2)")
        acceleration = np.full(robot.dof, ACCELERATION_FACTOR * peak)
    elif isinstance(value, list):
        acceleration = t.vector("acceleration_limit", robot.dof, what=f" (rad/s^2, one per joint {robot.joint_names})")
    else:
        acceleration = np.full(robot.dof, t.positive("acceleration_limit"))
    if not (acceleration > 0).all():
        raise t.error("acceleration_limit", f"expected positive numbers, got {acceleration.tolist()}")
    return velocity, acceleration


def _model(t: Table, demos: Demonstrations, duration: float) -> GMR:
    """The ``[model]`` table's mixture: from the model store when it was
    fitted to the same demonstrations and settings before, else by EM."""
    k = t.raw("n_components") if t.has("n_components") else 6
    reg = t.get("reg_covar", float, REG_COVAR)
    if reg < 0:
        raise t.error("reg_covar", f"expected a non-negative number, got {reg!r}")
    init = t.get("init", str, "time-bins")
    if init not in ("time-bins", "kmeans"):
        raise t.error("init", f"expected 'time-bins' or 'kmeans', got {init!r}")
    seed = t.get("seed", int, 0)
    if seed < 0:
        raise t.error("seed", f"expected a non-negative integer, got {seed!r}")
    if k == "bic":
        lo, hi = t.vector("bic_range", 2, DEFAULT_BIC_RANGE, " (the smallest and largest K)")
        if lo != int(lo) or hi != int(hi) or not 1 <= lo <= hi <= MAX_COMPONENTS:
            raise t.error("bic_range", f"expected two integers 1 <= low <= high <= {MAX_COMPONENTS}, got {[lo, hi]}")
        candidates: list[int] = list(range(int(lo), int(hi) + 1))
    elif isinstance(k, int) and not isinstance(k, bool) and 1 <= k <= MAX_COMPONENTS:
        if t.has("bic_range"):
            raise t.error("bic_range", 'only with n_components = "bic"')
        candidates = [k]
    else:
        raise t.error("n_components", f'expected an integer from 1 to {MAX_COMPONENTS} or "bic", got {k!r}')
    t.finish()
    settings = {"candidates": candidates, "bic": k == "bic", "reg_covar": repr(reg), "init": init, "seed": seed}
    key = model_key(demos, settings, duration)
    model = load_model(key)
    if model is not None:
        return model
    try:
        if k == "bic":
            model = GMR.select(demos, candidates, duration=duration, reg_covar=reg, init=init, random_state=seed)
        else:
            model = GMR(n_components=k, init=init, reg_covar=reg, random_state=seed).fit(demos, duration=duration)
    except ValueError as exc:
        raise t.error("n_components", str(exc)) from None
    store_model(key, model)
    return model


def _configuration(t: Table, key: str, robot: Robot, demos: Demonstrations, mean: Float) -> Float:
    value = t.raw(key) if t.has(key) else "demonstrations"
    from_demos = value == "demonstrations"
    if isinstance(value, dict):
        q = _hand_pose_configuration(t, key, robot, value, mean)
    else:
        q = (
            mean
            if from_demos
            else t.vector(key, robot.dof, what=f' (one angle per joint {robot.joint_names}) or "demonstrations"')
        )
    lim = robot.joint_limits
    outside = [
        f"{n} = {v:.4g} not in [{lo:.4g}, {hi:.4g}]" for n, v, (lo, hi) in zip(robot.joint_names, q, lim) if not lo <= v <= hi
    ]
    if outside:
        where = "the demonstrations' mean " + ("start" if key == "start" else "goal") if from_demos else "the value given"
        raise t.error(key, f"{where} has joint(s) outside their URDF limits: {', '.join(outside)}")
    return q


def _hand_pose_configuration(t: Table, key: str, robot: Robot, value: dict[str, Any], mean: Float) -> Float:
    """``{ position = [x, y, z], orientation = [qx, qy, qz, qw] }``: the
    joint angles that put the hand there, by IK from the demonstrations'
    mean posture, the redundancy settled toward it."""
    pose = Table(t.file, "task", value, label=f"[task] {key}")
    p = pose.vector("position", 3, what=" (the hand point, metres, in the base frame)")
    o = pose.vector("orientation", 4, None, " (a quaternion x, y, z, w)") if pose.has("orientation") else None
    pose.finish()
    if o is not None and abs(float(np.linalg.norm(o)) - 1.0) > 1e-3:
        raise t.error(key, f"orientation {o.tolist()} is not a unit quaternion (length {np.linalg.norm(o):.6g})")
    lim = robot.joint_limits
    seed = np.clip(mean, lim[:, 0], lim[:, 1])
    res = robot.ik(p, seed, orientation=o, rest=seed) if o is not None else robot.ik_posture(p, seed, seed)
    if not res.reached:
        angle = "" if res.angle_residual is None else f", {res.angle_residual:.3g} rad in orientation"
        raise t.error(key, f"the hand cannot reach that pose (best {1000 * res.residual:.3g} mm away{angle})")
    return res.q


def _shape(file: Path, group: str, i: int, data: Any) -> Shape:
    t = Table(file, f"scene.{group}", data, label=f"[[scene.{group}]] number {i + 1}")
    kind = t.get("type", str, required=True)
    if kind not in SHAPE_KEYS:
        raise t.error("type", f"expected one of {list(SHAPE_KEYS)}, got {kind!r}")
    extra = sorted(set(t.data) - {"type", "name", *SHAPE_KEYS[kind]})
    if extra:
        raise t.error(extra[0], f"not a key of a {kind} (its keys: type, name, {', '.join(SHAPE_KEYS[kind])})")
    name = t.get("name", str, f"{kind} {i + 1}")
    center = t.vector("center", 3, what=" (metres, in the robot's base frame)").tolist()
    rpy = t.vector("rpy", 3, (0.0, 0.0, 0.0), " (roll, pitch, yaw in radians)").tolist() if "rpy" in SHAPE_KEYS[kind] else []
    shape: Shape
    if kind == "box":
        size = t.vector("size", 3, what=" (full edge lengths, metres)")
        if not (size > 0).all():
            raise t.error("size", f"expected 3 positive edge lengths, got {size.tolist()}")
        shape = Box(center=center, size=size.tolist(), rpy=rpy, name=name)
    else:
        radius = t.positive("radius")
        if kind == "sphere":
            shape = Sphere(center=center, radius=radius, name=name)
        else:
            length = t.positive("length")
            cls = Cylinder if kind == "cylinder" else Capsule
            shape = cls(center=center, radius=radius, length=length, rpy=rpy, name=name)
    t.finish()
    return shape


def _scene(file: Path, data: Any) -> Scene:
    t = Table(file, "scene", data)
    groups: dict[str, list[Shape]] = {}
    for group in ("obstacles", "forbidden"):
        items = t.raw(group) if t.has(group) else []
        if not isinstance(items, list):
            raise t.error(group, f"expected an array of tables ([[scene.{group}]]), got {items!r}")
        try:
            groups[group] = [_shape(file, group, i, item) for i, item in enumerate(items)]
        except TaskFileError:
            raise
        except ValueError as exc:
            raise t.error(group, str(exc)) from None
    t.finish()
    return Scene(groups["obstacles"], groups["forbidden"])


def _method(t: Table) -> tuple[str, MethodConfig | None]:
    """``method`` and its ``[learning.<method>]`` settings."""
    from ..learning.policy_search import METHODS, method_config

    method = t.get("method", str, "nac")
    if method not in METHODS:
        raise t.error("method", f"expected one of {list(METHODS)}, got {method!r}")
    for other in METHODS:
        if other != method and other in t.data:
            raise t.error(other, f"settings for {other!r}, but method = {method!r}")
    if method == "nac":
        if "nac" in t.data:
            raise t.error("nac", "the NAC's settings are the keys of [learning] itself")
        return method, None
    table = t.raw(method) if t.has(method) else {}
    if not isinstance(table, dict):
        raise t.error(method, f"expected a table [learning.{method}], got {table!r}")
    try:
        return method, method_config(method, table)
    except ValueError as exc:
        raise TaskFileError(f"{t.file}: [learning.{method}] {exc}") from None


def _learning(t: Table) -> tuple[NACConfig, int, int | None, int]:
    learners = t.get("learners", int, DEFAULT_LEARNERS)
    if not 1 <= learners <= 100_000:
        raise t.error("learners", f"expected an integer from 1 to 100000, got {learners!r}")
    threads = t.get("threads", int)
    if threads is not None and not 1 <= threads <= 4096:
        raise t.error("threads", f"expected an integer from 1 to 4096, got {threads!r}")
    seed = t.get("seed", int, 0)
    if not 0 <= seed < 2**64:
        raise t.error("seed", f"expected a non-negative integer below 2**64, got {seed!r}")
    from ..learning.policy_search import METHODS

    nac = {k: v for k, v in t.data.items() if k not in ("learners", "threads", "seed", "method", *METHODS)}
    try:
        config = nac_table(nac, NACConfig(hand_tolerance=HAND_TOLERANCE, settle=True), section="learning")
    except ConfigError as exc:
        raise TaskFileError(f"{t.file}: {exc}") from None
    return config, learners, threads, seed


def _jsonable(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _jsonable(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_jsonable(v) for v in data]
    if isinstance(data, float) and not math.isfinite(data):
        return str(data)
    return data


def input_files(paths: list[Path]) -> list[Path]:
    """Every file of ``paths``, a folder (a ROS 2 bag, a folder of bags) by its files, sorted."""
    out: list[Path] = []
    for p in paths:
        out.extend(sorted(f for f in p.rglob("*") if f.is_file()) if p.is_dir() else [p])
    return out


def _digest(paths: list[Path]) -> str:
    h = hashlib.sha256()
    for f in input_files(paths):
        h.update(f.name.encode() + b"\0" + hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()


def _input_digests(task_file: Path, urdf: Path, demos: list[Path], robot: Robot) -> dict[str, str]:
    """SHA-256 of every input's contents, which results are tied to: the
    three files, and the collision geometry as the core tests it (each
    primitive, and each mesh as its hull's vertices), which covers the mesh
    files the URDF names."""
    shapes = json.dumps(robot._core.collision_shapes()).encode()
    return {
        "task_file": hashlib.sha256(task_file.read_bytes()).hexdigest(),
        "urdf": hashlib.sha256(urdf.read_bytes()).hexdigest(),
        "demonstrations": hashlib.sha256(demos[0].read_bytes()).hexdigest()
        if demos[0].is_file() and len(demos) == 1
        else _digest(demos),
        "collision_geometry": hashlib.sha256(shapes).hexdigest(),
    }


def load_task(path: str | os.PathLike[str]) -> TaskSetup:
    """Read a task file (see the module's documentation for its tables).

    The demonstrations' joints must be the robot's, named and ordered as in
    the URDF; start and goal default to the demonstrations' mean start and
    goal; the movement's duration to their mean duration. The start and
    goal must be collision-free.

    Returns
    -------
    TaskSetup

    Raises
    ------
    FileNotFoundError
        When the task file does not exist.
    TaskFileError
        For anything in it that cannot be used, with the file, table and key named.
    """
    data = read_toml(path, "task file", TaskFileError)
    file = Path(path).resolve()
    unknown = sorted(set(data) - set(TABLES))
    if unknown:
        raise TaskFileError(f"{file}: unknown table(s) {unknown}; known: {list(TABLES)}")
    for required in ("robot", "demonstrations"):
        if required not in data:
            raise TaskFileError(f"{file}: missing table [{required}]")

    robot = _robot(Table(file, "robot", data["robot"]))
    source = _demonstrations(Table(file, "demonstrations", data["demonstrations"]), robot)
    demos, dt = source.demonstrations, source.dt
    task_t = Table(file, "task", data.get("task", {}))
    duration = task_t.positive("duration", demos.mean_duration)
    ds_t = Table(file, "ds", data.get("ds", {}))
    velocity, acceleration = _motion_limits(ds_t, robot, demos)
    try:
        ds_cfg = build_table(DSConfig, "ds", {k: v for k, v in ds_t.data.items() if k not in MOTION_KEYS})
    except ConfigError as exc:
        raise TaskFileError(f"{file}: {exc}") from None
    try:
        ds = DynamicalSystem(
            alpha=ds_cfg.alpha,
            beta=ds_cfg.beta,
            dt=dt,
            duration=duration,
            robot=robot,
            contact=ds_cfg.contact,
            gamma_power=ds_cfg.gamma_power,
            velocity_limits=velocity,
            acceleration_limits=acceleration,
        )
    except ValueError as exc:  # a rate too fast for dt, a duration shorter than dt or of too many steps
        raise TaskFileError(f"{file}: [ds] / [task] duration / [demonstrations] dt: {exc}") from None
    # after the system, so that a duration or step it refuses is named as such
    model = _model(Table(file, "model", data.get("model", {})), demos, duration)
    scene = _scene(file, data.get("scene", {}))
    if scene.obstacles and not robot.collision_links:
        raise TaskFileError(
            f"{file}: [[scene.obstacles]] has {len(scene.obstacles)} obstacle(s), but no link of the robot has "
            "collision geometry"
            + (f" (ignore_meshes = true skipped {robot.ignored_mesh_links})" if robot.ignored_mesh_links else "")
            + ": nothing could ever be blocked"
        )
    start = _configuration(task_t, "start", robot, demos, demos.mean_start())
    goal = _configuration(task_t, "goal", robot, demos, demos.mean_goal())
    for key, q in (("start", start), ("goal", goal)):
        touching = robot.touches(q, scene)
        if touching:
            pairs = ", ".join(f"{a} - {b}" for a, b in touching)
            raise task_t.error(key, f"the arm is in collision there ({pairs})")
    reward: RewardKind = task_t.get("reward", str, "reach")
    if reward not in ("reach", "forbidden"):
        raise task_t.error("reward", f"expected 'reach' or 'forbidden', got {reward!r}")
    if reward == "forbidden" and not scene.forbidden:
        raise task_t.error("reward", "'forbidden' needs [[scene.forbidden]] volumes")
    name = task_t.get("name", str, file.stem)
    task_t.finish()
    learning = Table(file, "learning", data.get("learning", {}))
    method, method_settings = _method(learning)
    config, learners, threads, seed = _learning(learning)
    if method != "nac":
        from ..learning.policy_search import check_method

        try:
            check_method(method, config, method_settings)
        except ValueError as exc:
            raise learning.error("method", str(exc)) from None

    basis = model.modulation_basis(ds.times)
    task = Task(basis, start, goal, ds, robot, scene, reward=reward, name=name)
    settings = _jsonable(data)
    settings["robot"]["urdf"] = str(Table(file, "robot", data["robot"]).path("urdf"))
    demo_files = _demonstration_files(Table(file, "demonstrations", data["demonstrations"]))
    settings["demonstrations"]["file"] = (
        str(demo_files[0]) if isinstance(data["demonstrations"]["file"], str) else [str(f) for f in demo_files]
    )
    settings["learning"] = {
        **{f.name: getattr(config, f.name) for f in fields(NACConfig)},
        "learners": learners,
        "threads": threads,
        "seed": seed,
    }
    settings["model"] = {**settings.get("model", {}), "n_components_fitted": model.n_components}
    settings["inputs"] = _input_digests(file, Path(settings["robot"]["urdf"]), demo_files, robot)
    if method_settings is not None:
        settings["learning"][method] = {f.name: getattr(method_settings, f.name) for f in fields(method_settings)}
    settings["learning"]["method"] = method
    return TaskSetup(file, task, config, demos, model, learners, threads, seed, _jsonable(settings), method, method_settings)
