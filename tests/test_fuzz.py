"""Property-based tests of the parsers and constructors (hypothesis), random
mutants of every input kind through the public API, and numerical
invariants. A bad input must get a clean Python exception of a fitting type
(never a Rust panic, never a silent accept of a non-finite number)."""

import math
import random
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reachrl
from reachrl import GMR, Box, Capsule, Cylinder, Demonstrations, DynamicalSystem, Robot, Scene, Sphere, URDFError
from reachrl.paper.config import ConfigError, load_config

#: What a bad input may raise: anything else (a PanicException from Rust
#: above all) is a defect.
CLEAN = (ValueError, TypeError, FileNotFoundError)

#: Examples per property come from the hypothesis profile (tests/conftest.py):
#: a few hundred in CI, 100 000 with HYPOTHESIS_PROFILE=fuzz.
FAST = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

any_float = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-320, 1e308, -1.0]),
)


def finite_or_refused(make):
    """``make()`` returns finite numbers or raises a clean exception."""
    try:
        out = make()
    except CLEAN:
        return None
    return out


# -- URDF text ------------------------------------------------------------------
def urdf(origin, axis, limits, dims, geometry):
    xyz = " ".join(map(repr, origin[:3]))
    rpy = " ".join(map(repr, origin[3:]))
    shape = {
        "box": f'<box size="{dims[0]!r} {dims[1]!r} {dims[2]!r}"/>',
        "sphere": f'<sphere radius="{dims[0]!r}"/>',
        "cylinder": f'<cylinder radius="{dims[0]!r}" length="{dims[1]!r}"/>',
        "capsule": f'<capsule radius="{dims[0]!r}" length="{dims[1]!r}"/>',
    }[geometry]
    return f"""<robot name="r"><link name="a"/>
      <link name="b"><collision><geometry>{shape}</geometry></collision></link>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{" ".join(map(repr, axis))}"/>
        <limit lower="{limits[0]!r}" upper="{limits[1]!r}" effort="1" velocity="1"/></joint></robot>"""


@FAST
@given(
    origin=st.lists(any_float, min_size=6, max_size=6),
    axis=st.lists(any_float, min_size=3, max_size=3),
    limits=st.lists(any_float, min_size=2, max_size=2),
    dims=st.lists(any_float, min_size=3, max_size=3),
    geometry=st.sampled_from(["box", "sphere", "cylinder", "capsule"]),
)
def test_urdf_values_are_refused_or_give_finite_kinematics(origin, axis, limits, dims, geometry):
    robot = finite_or_refused(lambda: Robot.from_urdf_string(urdf(origin, axis, limits, dims, geometry)))
    if robot is None:
        return
    assert all(math.isfinite(v) for v in origin), "a non-finite origin was accepted"
    assert all(math.isfinite(v) for v in limits) and limits[0] < limits[1]
    q = np.array([np.clip(0.0, *robot.joint_limits[0])])
    assert np.all(np.isfinite(robot.link_poses(q))) and np.all(np.isfinite(robot.jacobian(q)))


def test_urdf_mutants_get_only_clean_errors():
    text = Robot.hoap3_urdf()
    rng = random.Random(5)
    numbers = ["nan", "inf", "-inf", "-1", "0", "1e308", "", "x", "1 2", "1 2 3 4"]
    accepted = 0
    for _ in range(2000):
        s = text
        for _ in range(rng.randint(1, 3)):
            quotes = [m.start() for m in re.finditer('"', s)]
            kind = rng.randrange(4)
            if kind == 0 and len(quotes) >= 2:
                i = rng.randrange(len(quotes) - 1)
                s = s[: quotes[i] + 1] + rng.choice(numbers) + s[quotes[i + 1] :]
            elif kind == 1:
                a = rng.randrange(len(s))
                s = s[:a] + s[a + rng.randint(1, 30) :]
            elif kind == 2:
                s = s.replace("revolute", rng.choice(["fixed", "prismatic", "floating"]), 1)
            else:
                a = rng.randrange(len(s))
                s = s[:a] + rng.choice("<>\"&'") + s[a:]
        try:
            robot = Robot.from_urdf_string(s)
        except URDFError:
            continue
        accepted += 1
        q = np.clip(np.zeros(robot.dof), robot.joint_limits[:, 0], robot.joint_limits[:, 1])
        assert np.all(np.isfinite(robot.link_poses(q)))
    assert accepted > 0


# -- TOML configuration files ---------------------------------------------------
TOML_VALUES = st.one_of(
    st.integers(-3, 100_000),
    st.floats(allow_nan=True, allow_infinity=True).map(lambda f: "nan" if f != f else repr(f)),
    st.sampled_from(['"episode"', '"step"', '"slide"', '"bounce"', "true", '"box"', "[1, 2]", "inf", "-inf"]),
)
TOML_KEYS = {
    "nac": [
        "exploration",
        "step",
        "critic",
        "mode",
        "stop",
        "sigma_scale",
        "alpha_learn",
        "step_decay",
        "beta_f",
        "h",
        "success_distance",
        "c2",
        "bogus",
    ],
    "ds": ["alpha", "beta", "contact", "bogus"],
    "demonstrations": ["count", "seed", "dt", "duration", "duration_jitter", "n_components", "reg_covar"],
    "experiment": ["runs", "grid", "grid_step", "starts"],
    "nonsense": ["x"],
}


@FAST
@given(
    st.lists(
        st.tuples(st.sampled_from(sorted(TOML_KEYS)), st.data()),
        min_size=1,
        max_size=3,
        unique_by=lambda t: t[0],
    )
)
def test_toml_configs_are_accepted_valid_or_refused_with_a_config_error(tmp_path_factory, tables):
    lines = []
    for section, data in tables:
        lines.append(f"[{section}]")
        keys = data.draw(st.lists(st.sampled_from(TOML_KEYS[section]), min_size=1, max_size=4, unique=True))
        for key in keys:
            lines.append(f"{key} = {data.draw(TOML_VALUES)}")
    path = tmp_path_factory.mktemp("cfg") / "c.toml"
    path.write_text("\n".join(lines) + "\n")
    try:
        cfg = load_config(path)
    except ConfigError:
        return
    # what was accepted is valid throughout
    n = cfg.nac
    for v in (n.sigma_scale, n.alpha_learn, n.beta_f, n.success_distance, cfg.ds.alpha, cfg.ds.beta, cfg.demonstrations.dt):
        assert math.isfinite(v) and v > 0


# -- demonstrations files -------------------------------------------------------
@FAST
@given(
    rows=st.lists(
        st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-2, 3)), min_size=4, max_size=4),
        max_size=12,
    ),
    header=st.sampled_from(["demo,t,q1,q2", "demo,t,q1", "t,q1,q2,q3", ""]),
)
def test_demonstration_csv_files_are_read_or_refused(tmp_path_factory, rows, header):
    path = tmp_path_factory.mktemp("demo") / "d.csv"
    path.write_text("\n".join([header] + [",".join(map(str, r)) for r in rows]) + "\n")
    demos = finite_or_refused(lambda: Demonstrations.load(path))
    if demos is not None:
        assert all(np.all(np.isfinite(t)) for t in demos.trajectories) and demos.dt > 0


# -- scene shapes ---------------------------------------------------------------
@FAST
@given(
    center=st.lists(any_float, min_size=3, max_size=3),
    a=any_float,
    b=any_float,
    kind=st.sampled_from(["box", "sphere", "cylinder", "capsule"]),
)
def test_shapes_are_made_finite_or_refused(center, a, b, kind):
    make = {
        "box": lambda: Box(center, [a, b, 0.1]),
        "sphere": lambda: Sphere(center, a),
        "cylinder": lambda: Cylinder(center, a, b),
        "capsule": lambda: Capsule(center, a, b),
    }[kind]
    shape = finite_or_refused(make)
    if shape is not None:
        assert all(math.isfinite(c) for c in shape.center)
        Scene([shape])


# -- random inputs through the rollouts and the learner -------------------------
def random_array(rng, shape):
    kind = rng.randrange(5)
    if kind == 0:
        shape = tuple(max(0, d + rng.choice([-1, 1])) for d in shape)
    a = np.random.default_rng(rng.randrange(1 << 30)).normal(size=shape)
    if kind == 1 and a.size:
        a.flat[rng.randrange(a.size)] = rng.choice([np.nan, np.inf, -np.inf])
    if kind == 2:
        a = a.astype(np.float32)
    if kind == 3:
        a = a.tolist()
    return a


def _calls(t, start, goal, u, means):
    """The public entry points a rollout's inputs reach."""
    return (
        lambda: t.ds.rollout(start, goal, u, robot=t.robot, scene=t.scene),
        lambda: t.ds.rollout_many(np.atleast_2d(np.asarray(start, dtype=float)), goal, u, robot=t.robot, scene=t.scene),
        lambda: reachrl.learn(
            reachrl.Task(t.basis, start, goal, t.ds, t.robot, t.scene), reachrl.NACConfig(max_trials=3), seed=1
        ),
        lambda: t.rollout(means),
    )


def test_random_rollout_and_learner_inputs_get_only_clean_errors(blocked_reach):
    t = blocked_reach
    rng = random.Random(3)
    n, s = t.ds.n_samples, t.ds.dof
    K = t.basis.mu.shape[0]
    for _ in range(400):
        arrays = [random_array(rng, shape) for shape in ((s,), (s,), (n, s), (K, s))]
        for call in _calls(t, *arrays):
            try:
                call()
            except CLEAN:
                pass


@FAST
@given(
    field=st.sampled_from(
        [
            "sigma_scale",
            "alpha_learn",
            "step_decay",
            "beta_f",
            "h",
            "epsilon",
            "success_distance",
            "max_trials",
            "gamma_d",
            "h_r",
            "epsilon_r",
            "c1",
            "exploration",
        ]
    ),
    value=st.one_of(any_float, st.integers(-5, 2**70), st.text(max_size=3), st.booleans(), st.none()),
)
def test_learner_settings_are_valid_or_refused(field, value):
    cfg = finite_or_refused(lambda: reachrl.NACConfig(**{field: value}))
    if cfg is not None:
        v = getattr(cfg, field)
        assert v is None or isinstance(v, str) or (not isinstance(v, bool) and (math.isfinite(v) or field == "step_decay"))


# -- numerical invariants -------------------------------------------------------
@FAST
@given(K=st.integers(1, 6), s=st.integers(1, 3), seed=st.integers(0, 10_000), spread=st.floats(0.01, 10.0))
def test_gmr_weights_sum_to_one_everywhere(K, s, seed, spread):
    rng = np.random.default_rng(seed)
    means = rng.normal(size=(K, 1 + s))
    A = rng.normal(size=(K, 1 + s, 1 + s))
    covs = A @ A.transpose(0, 2, 1) + 0.1 * np.eye(1 + s)
    model = GMR.from_parameters(np.full(K, 1 / K), means, covs)
    t = rng.normal(scale=spread * 100, size=50)
    h = model.responsibilities(t)
    assert np.all(np.isfinite(h)) and np.all(h >= 0)
    np.testing.assert_allclose(h.sum(axis=1), 1.0, atol=1e-12)


@FAST
@given(seed=st.integers(0, 10_000), scale=st.floats(0.1, 50.0), mode=st.sampled_from(["ds", "modulation"]))
def test_a_rollout_stays_inside_the_joint_limits(seed, scale, mode):
    rng = np.random.default_rng(seed)
    lim = np.sort(rng.uniform(-2, 2, size=(3, 2)), axis=1) + np.array([0.0, 0.3])
    ds = DynamicalSystem(joint_limits=lim, duration=1.0)
    start, goal = rng.uniform(lim[:, 0], lim[:, 1]), rng.normal(scale=3, size=3)
    traj = ds.rollout(start, goal, rng.normal(scale=scale, size=(ds.n_samples, 3)), mode=mode)
    assert np.all(traj.positions >= lim[:, 0]) and np.all(traj.positions <= lim[:, 1])


@pytest.fixture(scope="module")
def hoap3():
    return Robot.hoap3()


@FAST
@given(seed=st.integers(0, 10_000), n=st.integers(1, 5))
def test_collision_verdicts_do_not_depend_on_the_order_of_obstacles(hoap3, seed, n):
    rng = np.random.default_rng(seed)
    boxes = [
        Box(
            rng.uniform([-0.1, -0.4, -0.3], [0.35, 0.1, 0.2]),
            rng.uniform(0.01, 0.15, size=3),
            rpy=rng.uniform(-1, 1, 3),
            name=f"b{i}",
        )
        for i in range(n)
    ]
    order = rng.permutation(n)
    a, b = Scene(boxes), Scene([boxes[i] for i in order])
    qs = rng.uniform(hoap3.joint_limits[:, 0], hoap3.joint_limits[:, 1], size=(20, 4))
    np.testing.assert_array_equal(hoap3.in_collision(qs, a), hoap3.in_collision(qs, b))
    np.testing.assert_array_equal(hoap3.distance(qs, a), hoap3.distance(qs, b))


# -- task files -----------------------------------------------------------------
TASK_FILE = Path(__file__).resolve().parents[1] / "examples" / "tasks" / "arm7.toml"
#: Lines of the worked example's task file a mutant may rewrite (key = value).
TASK_LINES = [i for i, line in enumerate(TASK_FILE.read_text().splitlines()) if re.match(r"^\w+ = ", line) and "urdf" not in line]
TASK_VALUES = st.one_of(
    TOML_VALUES,
    st.sampled_from(['"demonstrations"', '"bic"', "[0.0, 0.0, 0.0]", "[1e9, 0, 0]", '"pibb"', '"cone"', "[]", "false", '""']),
    # the shapes of the hardening issue: tiny steps, huge counts and sizes, hostile names, deep tables
    st.sampled_from(["1e-300", "1e-7", "2147483647", "1e6", "1.3e154", "[1, 60]", '"<!--<script>"', "{a = {b = {c = 1}}}"]),
)


#: Task-file mutants a run tries (40 in CI; each fits a model unless the
#: model store has it): REACHRL_TASK_FUZZ=100000 for a long run.
TASK_FUZZ = int(__import__("os").environ.get("REACHRL_TASK_FUZZ", "40"))


@settings(FAST, max_examples=TASK_FUZZ)
@given(st.lists(st.tuples(st.sampled_from(TASK_LINES), TASK_VALUES), min_size=1, max_size=3))
def test_task_file_mutants_load_or_are_refused_with_a_task_file_error(tmp_path_factory, edits):
    """The worked example with up to three values replaced at random loads
    into a usable task or is refused with a TaskFileError naming the file."""
    from reachrl.taskfile import TaskFileError, load_task

    root = TASK_FILE.parents[2]
    lines = (
        TASK_FILE.read_text()
        .replace('"../../urdf', f'"{root}/urdf')
        .replace('"arm7_demos.csv"', f'"{TASK_FILE.parent}/arm7_demos.csv"')
        .splitlines()
    )
    for i, value in edits:
        lines[i] = f"{lines[i].split(' = ')[0]} = {value}"
    path = tmp_path_factory.mktemp("task") / "t.toml"
    path.write_text("\n".join(lines) + "\n")
    try:
        setup = load_task(path)
    except TaskFileError as exc:
        assert str(path) in str(exc)
        return
    assert setup.task.ds.dof == 7 and np.isfinite(setup.task.start).all() and setup.learners >= 1


@pytest.fixture(scope="module")
def stored_result(blocked_reach):
    return reachrl.learn(blocked_reach, reachrl.NACConfig(max_trials=50)).to_arrays()


def _tampered(value: np.ndarray, how: str) -> np.ndarray | None:
    """One way a hand edit or a truncated copy spoils an array (None: drop it)."""
    a = np.asarray(value)
    return {
        "drop": None,
        "2-d": np.atleast_2d(a).repeat(2, axis=0),
        "shorter": a.reshape(-1)[:-1] if a.size else a.reshape(-1),
        "text": np.array(["x"] * max(a.size, 1)),
        "scalar nan": np.array(np.nan),
        "empty": np.zeros((0,)),
        "null": np.array(None, dtype=object),
    }[how]


@FAST
@given(
    keys=st.lists(st.integers(0, 10_000), min_size=1, max_size=3),
    hows=st.lists(st.sampled_from(["drop", "2-d", "shorter", "text", "scalar nan", "empty", "null"]), min_size=3, max_size=3),
)
def test_tampered_result_files_load_or_are_refused(tmp_path_factory, stored_result, keys, hows):
    """A result .npz whose arrays were dropped, reshaped, shortened or
    retyped reads back or is a ValueError naming the file; never a traceback
    of another kind (object arrays are never unpickled)."""
    arrays = dict(stored_result)
    names = sorted(arrays)
    for k, how in zip(keys, hows):
        name = names[k % len(names)]
        if name not in arrays:
            continue
        spoiled = _tampered(arrays[name], how)
        if spoiled is None:
            arrays.pop(name, None)
        else:
            arrays[name] = spoiled
    path = tmp_path_factory.mktemp("npz") / "learner_0000.npz"
    np.savez(path, **arrays)
    try:
        reachrl.LearningResult.load(path)
    except ValueError as exc:
        assert str(path) in str(exc)


@FAST
@given(
    value=st.recursive(
        st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
        lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
        max_leaves=8,
    ),
    key=st.sampled_from(["experiment", "seed", "quick", "runs", "config", None]),
)
def test_tampered_experiment_settings_are_read_or_refused(tmp_path_factory, value, key):
    """An experiment's settings.json with any JSON in place of a field (or
    of the whole file) is read back or refused with a ValueError."""
    import json

    from reachrl.paper.experiments.registry import stored_settings

    marker = {"experiment": "fig7", "seed": 0, "quick": True, "runs": 1, "config": {"task": "box"}}
    data = value if key is None else {**marker, key: value}
    out = tmp_path_factory.mktemp("exp")
    (out / "settings.json").write_text(json.dumps(data))
    try:
        stored_settings(out)
    except ValueError:
        pass


# -- random arguments through every public query of a robot, a scene and a system
HOSTILE_NUMBERS = [0, -1, 1, 2, 0.5, 1e-300, 1e300, float("nan"), float("inf"), -0.0, 10**6, 2**40, True, "3", None]


def _queries(t, rng):
    """Every public query of the robot, scene and system, each with random
    arrays near the right shapes and hostile numbers for its options."""
    robot, scene, ds = t.robot, t.scene, t.ds
    s = ds.dof
    arr = lambda *shape: random_array(rng, shape)  # noqa: E731
    num = lambda: rng.choice(HOSTILE_NUMBERS)  # noqa: E731
    rows = rng.choice([0, 1, 3])
    traj = t.rollout()
    bent = reachrl.Trajectory(
        traj.times, np.asarray(arr(*traj.positions.shape), dtype=float), traj.velocities, traj.blocked, traj.goal
    )
    return (
        lambda: robot.fk(arr(s)),
        lambda: robot.link_poses(arr(s)),
        lambda: robot.jacobian(arr(s)),
        lambda: robot.hand_position(arr(rows, s)),
        lambda: robot.hand_pose(arr(s)),
        lambda: robot.distance(arr(rows, s), scene),
        lambda: robot.in_collision(arr(s), scene),
        lambda: robot.hand_in_forbidden(arr(rows, s), scene),
        lambda: robot.link_distances(arr(rows, s), scene),
        lambda: robot.touches(arr(s), scene),
        lambda: robot.ik(arr(3), q0=arr(s), tolerance=num(), max_iterations=rng.choice([1, 5, 0, -3, 2.5]), damping=num()),
        lambda: robot.ik(arr(3), orientation=arr(4), rest=arr(s), restarts=rng.choice([0, 1, 3, -1])),
        lambda: robot.ik_posture(arr(3), arr(s), arr(s), gain=num(), max_iterations=rng.choice([1, 5, 0])),
        lambda: robot.ik_path(arr(rows, 3), orientations=arr(rows, 4) if rng.random() < 0.5 else None, max_jump=num()),
        lambda: ds.settle(
            bent, rest_speed=num(), max_time=rng.choice([0.0, 0.1, -1.0, float("nan"), 1e9]), robot=robot, scene=scene
        ),
        lambda: ds.rollout_many(arr(rows, s), arr(s), None, robot=robot, scene=scene),
        lambda: scene.forbidden_distances(arr(rows, 3)),
        lambda: scene.in_forbidden(arr(3)),
        lambda: t.hand_path(arr(rows, s)),
        lambda: t.modulation(arr(*t.basis.mu.shape)),
    )


def test_random_arguments_to_every_query_get_only_clean_errors(blocked_reach):
    rng = random.Random(11)
    for _ in range(150):
        for call in _queries(blocked_reach, rng):
            try:
                call()
            except CLEAN:
                pass


def test_ik_counts_are_whole_numbers_in_range(blocked_reach):
    robot = blocked_reach.robot
    for kw, message in [
        (dict(restarts=-1), "restarts must be a whole number from 0 to 1000, got -1"),
        (dict(max_iterations=2.5), "max_iterations must be a whole number from 1 to 100000, got 2.5"),
        (dict(max_iterations=0), "max_iterations must be a whole number"),
        (dict(max_iterations=10**12), "max_iterations must be a whole number"),
        (dict(restarts=True), "restarts must be a whole number"),
    ]:
        with pytest.raises(ValueError, match=message):
            robot.ik([0.1, 0.1, 0.1], **kw)
    with pytest.raises(ValueError, match="max_iterations must be a whole number"):
        robot.ik_posture([0.1, 0.1, 0.1], np.zeros(robot.dof), np.zeros(robot.dof), max_iterations=-3)
