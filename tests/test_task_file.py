"""A user's own problem from files: the worked example's task file through
`reachrl check` and `reachrl learn`, and every kind of broken file refused
with the key named."""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reachrl import LearningResult, Scene, load_task
from reachrl.cli import main
from reachrl.taskfile import TaskFileError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "tasks" / "arm7.toml"


def variant(tmp_path: Path, old: str, new: str, name: str = "task.toml") -> Path:
    """The worked example's task file with ``old`` replaced by ``new``, its paths made absolute."""
    text = EXAMPLE.read_text()
    assert old in text, old
    text = text.replace(old, new)
    text = text.replace('"../../urdf', f'"{ROOT}/urdf').replace('"arm7_demos.csv"', f'"{EXAMPLE.parent}/arm7_demos.csv"')
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def setup():
    return load_task(EXAMPLE)


def test_the_worked_example_loads_as_written(setup):
    robot = setup.task.robot
    assert robot.dof == 7 and robot.joint_names == [f"a{i}" for i in range(1, 8)]
    assert robot.self_collision and len(robot.collision_links) == 7
    assert setup.demonstrations.joint_names == robot.joint_names
    np.testing.assert_allclose(setup.task.start, setup.demonstrations.mean_start())
    assert [o.name for o in setup.task.scene.obstacles] == ["table", "block"]
    assert setup.model.n_components == 5 and setup.learners == 8
    assert setup.config.max_trials == 3000


def test_check_reports_the_blocked_unlearned_movement(capsys):
    assert main(["check", str(EXAMPLE)]) == 0
    out = capsys.readouterr().out
    assert "valid" in out and "BLOCKED" in out and "nearest obstacle: block" in out
    assert "the hand within 5 mm, at the end of the movement brought to rest" in out


def test_learn_writes_a_collision_free_trajectory_that_reaches_the_goal(tmp_path, setup, capsys):
    out = tmp_path / "out"
    code = main(["learn", str(EXAMPLE), "--out", str(out), "--learners", "2", "--no-progress"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and summary["learners"] == 2
    assert summary["reachrl_version"] and summary["settings"]["learning"]["learners"] == 8
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    names = setup.joint_names
    assert rows[0] == ["t", *names, *(f"{n}_velocity" for n in names)]
    table = np.array(rows[1:], dtype=float)
    q, v = table[:, 1 : 1 + len(names)], table[:, 1 + len(names) :]
    ds = setup.task.ds
    n = ds.n_samples
    np.testing.assert_allclose(table[:, 0], np.arange(len(table)) * ds.dt)
    assert len(table) >= n  # the movement, then the tail that brings it to rest
    assert np.linalg.norm(q[-1] - setup.task.goal) < setup.config.success_distance
    robot, scene = setup.task.robot, setup.task.scene
    assert not robot.in_collision(q, scene).any()
    assert (np.asarray(robot.distance(q, scene)) > 0).all()  # the default success: no step touches
    best = LearningResult.load(out / "runs" / f"learner_{summary['best_learner']:04d}.npz")
    np.testing.assert_array_equal(q[:n], best.ds_trajectory.positions)
    # a movement the joints can follow: from rest to rest, within the URDF's
    # velocity limits and the acceleration limit at every row
    assert np.all(v[0] == 0) and np.abs(v[-1]).max() < 0.005
    assert np.all(np.abs(v) <= robot.velocity_limits * (1 + 1e-12))
    assert np.abs(np.diff(v, axis=0)).max() / ds.dt <= ds.acceleration_limits.max() * (1 + 1e-9)
    companion = json.loads((out / "trajectory.json").read_text())
    assert companion["samples"] == len(table) and companion["final_speed"] < 0.005
    assert [c["name"] for c in companion["clearances"]] == ["table", "block"]
    for f in ("model.npz", "learners.npz"):
        assert (out / f).stat().st_size > 1000, f
    # figures only when asked: on a finished folder they come without learning again
    assert summary["files"]["figures"] == [] and not list(out.glob("*.png"))
    assert "reachrl view" in capsys.readouterr().out
    runs = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    assert main(["learn", str(EXAMPLE), "--out", str(out), "--learners", "2", "--no-progress", "--figures"]) == 0
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()} == runs
    again = json.loads((out / "summary.json").read_text())
    assert again["files"]["figures"] == ["paths.png", "paths.pdf", "joints.png", "joints.pdf"]
    assert {k: v for k, v in again.items() if k != "files"} == {k: v for k, v in summary.items() if k != "files"}
    for f in again["files"]["figures"]:
        assert (out / f).stat().st_size > 1000, f
    assert str(out / "paths.png") in capsys.readouterr().out


def test_learn_resumes_and_refuses_other_settings(tmp_path):
    out = tmp_path / "out"
    args = ["learn", str(EXAMPLE), "--out", str(out), "--learners", "3", "--no-progress"]
    assert main(args) == 0
    first = json.loads((out / "summary.json").read_text())
    (out / "runs" / "learner_0001.npz").unlink()
    assert main(args) == 0
    again = json.loads((out / "summary.json").read_text())
    assert again["per_learner"] == [
        {**p, "learning_time_s": a["learning_time_s"]} for p, a in zip(first["per_learner"], again["per_learner"])
    ]
    assert main([*args, "--seed", "5"]) == 2  # another seed into the same folder


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('urdf = "../../urdf/arm7/arm7.urdf"', 'urdf = "../../urdf/arm7/missing.urdf"', r"\[robot\] urdf: no URDF file"),
        ('file = "arm7_demos.csv"', 'file = "nowhere.csv"', r"\[demonstrations\] file: no demonstration file"),
        ("[model]", "[models]", r"unknown table\(s\) \['models'\]"),
        ("n_components = 5", "n_components = 5\ncomponents = 4", r"\[model\] unknown key\(s\) \['components'\]"),
        ("max_trials = 3000", "max_trial = 3000", r"\[learning\] unknown key\(s\) \['max_trial'\]"),
        ('start = "demonstrations"', "start = [0.0, 0.5, 0.0]", r"\[task\] start: expected a list of 7 numbers"),
        ("size = [0.06, 0.06, 0.32]", "size = [0.06, 0.32]", r"\[\[scene.obstacles\]\] number 2 size: expected a list of 3"),
        ('type = "box"\nname = "block"', 'type = "cone"\nname = "block"', r"number 2 type: expected one of"),
        ("size = [0.06, 0.06, 0.32]", "radius = 0.1", r"number 2 radius: not a key of a box"),
        ("center = [0.56, 0.0, 0.16]", "center = [0.50, -0.35, 0.30]", r"\[task\] start: the arm is in collision there"),
        ("self_collision = true", "self_collision = true\nignore_meshes = true", r"no link of the robot has collision"),
        ("n_components = 5", 'n_components = "many"', r'\[model\] n_components: expected an integer from 1 to 30 or "bic"'),
        ("max_trials = 3000", "max_trials = -3", r"\[learning\] NACConfig.max_trials must be a positive integer"),
        ("max_trials = 3000", 'max_trials = 3000\nclearance = "far"', r"\[learning\] NACConfig.clearance must be a number"),
        ('reward = "reach"', 'reward = "forbidden"', r"\[task\] reward: 'forbidden' needs \[\[scene.forbidden\]\]"),
        ("learners = 8", "learners = 0", r"\[learning\] learners: expected an integer from 1"),
        ("tip_offset = [0.0, 0.0, 0.10]", "tip_offset = [0.0, nan, 0.10]", r"\[robot\] tip_offset: expected a list of 3"),
        (
            "self_collision = true",
            'self_collision = true\nfixed_joints = { a1 = "open" }',
            r"\[robot\] fixed_joints: expected a table",
        ),
        (
            "self_collision = true",
            "self_collision = true\nfixed_joints = { a1 = 0.1 }",
            r"\[robot\] urdf: fixed_joints names .a1., a joint of the chain",
        ),
        (
            "self_collision = true",
            "self_collision = true\nfixed_joints = { grip = 0.1 }",
            r"\[robot\] urdf: fixed_joints names .grip., which is not a joint",
        ),
        ("[task]", "[ds]\nvelocity_scale = 1.5\n\n[task]", r"\[ds\] velocity_scale: expected a number in \(0, 1\]"),
        ("[task]", "[ds]\nacceleration_limit = -1.0\n\n[task]", r"\[ds\] acceleration_limit: expected a positive number"),
        ("[task]", "[ds]\nacceleration_limit = [1.0, 2.0]\n\n[task]", r"\[ds\] acceleration_limit: expected a list of 7"),
    ],
)
def test_broken_task_files_are_refused_with_the_key_named(tmp_path, capsys, old, new, message):
    path = variant(tmp_path, old, new)
    with pytest.raises(TaskFileError, match=message):
        load_task(path)
    assert main(["check", str(path)]) == 2
    assert str(path) in capsys.readouterr().err


def test_demonstrations_must_name_the_robots_joints(tmp_path):
    demos = tmp_path / "demos.csv"
    text = (EXAMPLE.parent / "arm7_demos.csv").read_text().split("\n", 1)
    demos.write_text(text[0].replace("a7", "wrist") + "\n" + text[1])
    path = variant(tmp_path, "[demonstrations]", "[demonstrations]").read_text()
    path = path.replace(f'"{EXAMPLE.parent}/arm7_demos.csv"', f'"{demos}"')
    (tmp_path / "task.toml").write_text(path)
    message = r"\[demonstrations\] file: .*no column for the joint\(s\) \['a7'\].*'wrist'.*name the columns as the URDF"
    with pytest.raises(TaskFileError, match=message):
        load_task(tmp_path / "task.toml")


def test_a_missing_task_file_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(FileNotFoundError, match="no task file"):
        load_task(tmp_path / "none.toml")
    assert main(["check", str(tmp_path / "none.toml")]) == 2
    assert "no task file" in capsys.readouterr().err


def test_shapes_forbidden_volumes_and_bic_from_a_file(tmp_path):
    extra = """[model]
n_components = "bic"
bic_range = [2, 4]

[[scene.forbidden]]
type = "sphere"
name = "keep out"
center = [0.55, 0.0, 0.30]
radius = 0.05

[[scene.obstacles]]
type = "capsule"
center = [0.2, 0.6, 0.3]
radius = 0.03
length = 0.2
rpy = [1.5708, 0.0, 0.0]
"""
    path = variant(tmp_path, "[model]\nn_components = 5\n", extra)
    s = load_task(path)
    assert 2 <= s.model.n_components <= 4
    assert [type(o).__name__ for o in s.task.scene.obstacles] == ["Capsule", "Box", "Box"]
    assert s.task.scene.forbidden[0].name == "keep out" and s.task.scene.in_forbidden([0.55, 0.0, 0.31])


def test_a_task_file_chooses_a_black_box_method(tmp_path):
    path = variant(tmp_path, "max_trials = 3000", 'max_trials = 3000\nmethod = "pibb"\n\n[learning.pibb]\nsamples = 12')
    s = load_task(path)
    assert s.method == "pibb" and s.method_settings.samples == 12
    assert s.settings["learning"]["pibb"]["samples"] == 12
    out = tmp_path / "out"
    assert main(["learn", str(path), "--out", str(out), "--learners", "1", "--no-progress", "--no-figures"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and summary["settings"]["learning"]["method"] == "pibb"
    for old, new, message in [
        ("max_trials = 3000", 'max_trials = 3000\nmethod = "ga"', r"\[learning\] method: expected one of"),
        ("max_trials = 3000", 'max_trials = 3000\nmethod = "pibb"\n\n[learning.pibb]\nsample = 3', r"\[learning.pibb\] unknown"),
        ("max_trials = 3000", "max_trials = 3000\n\n[learning.cmaes]\nsigma0 = 2.0", r"\[learning\] cmaes: settings for 'cmaes'"),
        ("max_trials = 3000", 'max_trials = 3000\nmethod = "power"\n\n[learning.power]\nbest = 0', r"PoWERConfig.best"),
    ]:
        with pytest.raises(TaskFileError, match=message):
            load_task(variant(tmp_path, old, new, name="bad.toml"))


def test_the_example_files_are_what_their_script_writes(tmp_path):
    script = ROOT / "examples" / "tasks" / "make_arm7.py"
    copy = tmp_path / "repo"
    for part in ("urdf/arm7/arm7.urdf", "examples/tasks/make_arm7.py"):
        (copy / part).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / part, copy / part)
    subprocess.run([sys.executable, str(copy / "examples/tasks/make_arm7.py")], check=True, capture_output=True)
    assert script.exists()
    # The script's trigonometry and IK run on NumPy, whose kernels round per
    # CPU: the files are compared to what that rounding can move (float32
    # corners to 1e-7 m, joint angles to 1e-12 rad), their layout exactly.
    for mesh in sorted((ROOT / "urdf/arm7/meshes").glob("*.stl")):
        head, tris = _stl(mesh)
        new_head, new_tris = _stl(copy / "urdf/arm7/meshes" / mesh.name)
        assert new_head == head, mesh.name
        np.testing.assert_allclose(new_tris, tris, rtol=0, atol=1e-7, err_msg=mesh.name)
    new_csv, old_csv = (
        path.read_text().splitlines() for path in (copy / "examples/tasks/arm7_demos.csv", ROOT / "examples/tasks/arm7_demos.csv")
    )
    assert new_csv[0] == old_csv[0] and len(new_csv) == len(old_csv)
    new_rows, old_rows = (np.array([[float(v) for v in row.split(",")] for row in rows[1:]]) for rows in (new_csv, old_csv))
    np.testing.assert_array_equal(new_rows[:, :2], old_rows[:, :2])  # demonstration and time
    np.testing.assert_allclose(new_rows[:, 2:], old_rows[:, 2:], rtol=0, atol=1e-12)


def _stl(path: Path) -> tuple[bytes, np.ndarray]:
    """A binary STL's header and count, and its normals and corners."""
    raw = path.read_bytes()
    n = int(np.frombuffer(raw, "<u4", 1, 80)[0])
    record = np.dtype([("v", "<f4", (12,)), ("attr", "<u2")])
    return raw[:84], np.frombuffer(raw, record, n, 84)["v"].astype(np.float64)


def test_the_meshes_are_the_capsules_they_describe():
    """Each link's hull distance to a small box 20 cm away along x equals the
    capsule's analytic distance to it."""
    from reachrl import Box, Robot

    sys.path.insert(0, str(ROOT / "examples" / "tasks"))
    import make_arm7

    robot = Robot.from_urdf(ROOT / "urdf/arm7/arm7.urdf", package_dirs=[ROOT / "urdf"])
    q = np.zeros(7)  # the arm straight up: link k's axis is the world z axis
    poses = robot.link_poses(q)
    for name, (r, z0, z1) in make_arm7.CAPSULES.items():
        if name == "link0":
            continue  # fixed to the base: not collision-tested
        k = robot.link_names.index(name)
        x0 = poses[k][0, 3]
        z_mid = poses[k][2, 3] + (z0 + z1) / 2
        # a small plate 20 cm in +x from the link's axis at its middle: nearer it than any other link
        wall = Box(center=(x0 + 0.2 + 0.005, 0.0, z_mid), size=(0.01, 0.01, 0.001), name="wall")
        d = float(robot.distance(q, Scene([wall])))
        # a vertex of each ring points along +x: the hull reaches the full radius there (float32 STL)
        assert d == pytest.approx(0.2 - r, abs=1e-6), name


def test_a_system_too_fast_for_its_step_names_the_tables(tmp_path):
    path = variant(tmp_path, '[task]\nstart = "demonstrations"', '[ds]\nalpha = 500.0\n\n[task]\nstart = "demonstrations"')
    with pytest.raises(TaskFileError, match=r"\[ds\] / \[task\] duration / \[demonstrations\] dt: alpha \* dt must be at most 1"):
        load_task(path)


def test_a_fitted_model_is_stored_and_reused_and_a_change_refits(tmp_path, monkeypatch):
    """The second load of a task file takes its model from the store (the
    same parameters, no EM); a changed demonstration or [model] setting is
    fitted anew; with the model stored, `check` imports neither scikit-learn
    nor matplotlib."""
    from reachrl.imitation import gmr as gmr_module

    monkeypatch.setenv("REACHRL_CACHE", str(tmp_path / "store"))
    first = load_task(EXAMPLE)
    assert len(list((tmp_path / "store" / "models").glob("*.npz"))) == 1
    fits = []
    monkeypatch.setattr(gmr_module.GMR, "fit", lambda self, *a, **k: fits.append(1) or pytest.fail("refitted"))
    again = load_task(EXAMPLE)
    np.testing.assert_array_equal(again.model.means, first.model.means)
    np.testing.assert_array_equal(again.task.basis.h, first.task.basis.h)
    monkeypatch.undo()
    monkeypatch.setenv("REACHRL_CACHE", str(tmp_path / "store"))
    other = load_task(variant(tmp_path, "n_components = 5", "n_components = 4"))
    assert other.model.n_components == 4
    demos = tmp_path / "demos.csv"
    lines = (EXAMPLE.parent / "arm7_demos.csv").read_text().splitlines()
    rows = [r.split(",") for r in lines[1:]]
    rows[5][3] = repr(float(rows[5][3]) + 1e-3)
    demos.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n")
    changed = load_task(variant(tmp_path, 'file = "arm7_demos.csv"', f'file = "{demos}"', name="changed.toml"))
    assert not np.array_equal(changed.model.means, first.model.means)
    assert len(list((tmp_path / "store" / "models").glob("*.npz"))) == 3
    # with the model stored, neither check nor learn (figures off by default) loads scikit-learn or matplotlib
    env = {**__import__("os").environ, "REACHRL_CACHE": str(tmp_path / "store")}
    for command in (["check"], ["learn", "--learners", "1", "--no-progress", "--out", str(tmp_path / "L")]):
        code = (
            f"import sys; from reachrl.cli import main; main([{command[0]!r}, sys.argv[1], *{command[1:]!r}]); "
            "print(sorted(m for m in ('sklearn', 'matplotlib') if m in sys.modules))"
        )
        out = subprocess.run([sys.executable, "-c", code, str(EXAMPLE)], capture_output=True, text=True, env=env, check=True)
        assert out.stdout.strip().splitlines()[-1] == "[]", command


def test_clearance_is_reported_per_obstacle_with_link_and_time_start_and_goal_apart(setup):
    from reachrl.taskfile.run import path_report

    task, robot = setup.task, setup.task.robot
    traj = task.rollout()
    rep = path_report(setup, traj)
    assert [c["name"] for c in rep.clearances] == [o.name for o in task.scene.obstacles]
    for c, ob in zip(rep.clearances, task.scene.obstacles, strict=True):
        alone = Scene([ob])
        along = np.asarray(robot.distance(traj.positions, alone))
        n = int(np.argmin(along[1:])) + 1
        assert c["path"]["distance_m"] == pytest.approx(along[n], abs=1e-12)
        assert c["path"]["time_s"] == pytest.approx(task.ds.times[n])
        assert c["start"]["distance_m"] == pytest.approx(float(robot.distance(task.start, alone)), abs=1e-12)
        assert c["goal"]["distance_m"] == pytest.approx(float(robot.distance(task.goal, alone)), abs=1e-12)
        # the nearest link is the one whose own distance is that small
        i = robot.collision_links.index(c["path"]["link"])
        assert robot.link_distances(traj.positions[n], alone)[0, i, 0] == pytest.approx(along[n], abs=1e-12)
    blocked = next(c for c in rep.clearances if c["name"] == "block")
    assert blocked["path"]["distance_m"] < 1e-3 and blocked["start"]["distance_m"] > 0.2  # stopped at the block
