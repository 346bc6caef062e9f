"""Demonstrations from real recordings: jittered CSVs and ROS bags written by
rosbags itself (ROS 1 and ROS 2), hand poses through orientation IK, and the
learned movement out as a JointTrajectory read back by rosbags."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from reachrl.controllers.joint_trajectory import JointTrajectory
from reachrl.imitation.demos import Demonstrations
from reachrl.imitation.recording import Recording, ResampleOptions
from reachrl.recordings.hand_poses import joint_recording, read_hand_poses
from reachrl.recordings.rosbag import read_bags
from reachrl.taskfile.load import TaskFileError, load_task

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "tasks"
sys.path.insert(0, str(EXAMPLES))
from make_teach_bag import REST, session, write_joint_states  # noqa: E402

DEMOS = Demonstrations.load(EXAMPLES / "arm7_demos.csv")
#: Resampled recordings agree with the clean data to the jitter times the
#: peak joint speed (0.5 ms x about 5 rad/s), measured 2.9e-3 rad.
TOLERANCE = 5e-3


def clean_recording() -> Recording:
    """The teaching session without jitter: each demonstration with its
    rests, sampled at exactly 250 Hz."""
    ts, qs = [], []
    for q in DEMOS.trajectories:
        T = (len(q) - 1) * DEMOS.dt
        t = np.arange(-REST, T + REST, 1 / 250)
        knots = np.r_[-REST, DEMOS.dt * np.arange(len(q)), T + REST]
        values = np.vstack([q[:1], q, q[-1:]])
        ts.append(t)
        qs.append(np.column_stack([np.interp(t, knots, values[:, j]) for j in range(q.shape[1])]))
    return Recording.from_arrays(ts, qs, DEMOS.joint_names)


def assert_same(a: Demonstrations, b: Demonstrations, tol: float = TOLERANCE) -> None:
    assert len(a) == len(b) and a.joint_names == b.joint_names and a.dt == b.dt
    assert [len(t) for t in a.trajectories] == [len(t) for t in b.trajectories]
    assert max(np.abs(x - y).max() for x, y in zip(a.trajectories, b.trajectories, strict=True)) <= tol


# -- resampling ---------------------------------------------------------------------
def jittered_csv(path: Path, seed: int = 0) -> Path:
    times, q = session(DEMOS.trajectories, DEMOS.dt, seed)
    # one demonstration a block of the session, split at its silences
    starts = np.r_[0, np.flatnonzero(np.diff(times) > 1.0) + 1, len(times)]
    lines = ["t,demo," + ",".join(reversed(DEMOS.joint_names)) + ",gripper"]  # another column order, an extra joint
    for d, (a, b) in enumerate(zip(starts[:-1], starts[1:], strict=True)):
        for i in range(a, b):
            lines.append(f"{float(times[i] - times[a])!r},{d}," + ",".join(repr(float(v)) for v in q[i, ::-1]) + ",0.04")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_jittered_csv_resamples_to_the_clean_recording(tmp_path):
    rec = Recording.from_csv(jittered_csv(tmp_path / "jitter.csv"))
    assert rec.uniform_step() is None
    got = rec.select(DEMOS.joint_names).resample()
    want = clean_recording().resample()
    assert_same(got, want)
    # the rest before and after is trimmed
    untrimmed = rec.select(DEMOS.joint_names).resample(trim=False)
    assert all(len(u) - len(g) >= 2 * REST / got.dt - 10 for u, g in zip(untrimmed.trajectories, got.trajectories))
    # and the movement is the demonstrated one: the clean demonstrations, trimmed alike
    assert got.mean_duration < DEMOS.mean_duration and abs(got.mean_duration - DEMOS.mean_duration) < 0.2


def test_jittered_demonstrations_are_refused_by_the_uniform_reader_with_the_line(tmp_path):
    with pytest.raises(ValueError, match=r"demonstration 0, line \d+: t advances by .* not sampled at one constant dt"):
        Demonstrations.load(jittered_csv(tmp_path / "jitter.csv"))


def recording(**change: object) -> Recording:
    t = np.linspace(0.0, 2.0, 101) + np.r_[0, np.full(99, 1e-4), 0]
    q = np.column_stack([np.sin(t), 0.5 * t])
    times, values = [t.copy(), t.copy()], [q.copy(), q.copy()]
    if "time" in change:
        times[1][change["time"]] = times[1][change["time"] - 1] - 0.001  # type: ignore[operator]
    if "gap" in change:
        times[1][50:] += change["gap"]  # type: ignore[operator]
    if "nan" in change:
        values[1][change["nan"], 1] = np.nan  # type: ignore[index]
    if "value" in change:
        values[1][30, 0] = change["value"]  # type: ignore[assignment]
    if "short" in change:
        times[1], values[1] = times[1][:3], values[1][:3]
    if "far" in change:
        values[1] = values[1] - np.array([0.0, 1.2])
    return Recording.from_arrays(times, values, ["j1", "j2"], "rec.csv")


LIMITS = np.array([[-2.0, 2.0], [-2.0, 2.0]])


@pytest.mark.parametrize(
    "change, message",
    [
        ({"time": 40}, r"rec.csv: demonstration 1, sample 40: time .* does not advance past the previous sample's"),
        ({"gap": 0.25}, r"demonstration 1, sample 50: a gap of 0.27 s after t = 0.98\d* s \(at most max_gap = 0.1 s"),
        ({"nan": 12}, r"demonstration 1, sample 12: joint j2 is nan"),
        ({"value": 2.5}, r"demonstration 1, sample 30: joint j1 = 2.5 is outside its limits \[-2, 2\]"),
        ({"short": True}, r"demonstration 1 has 3 sample\(s\); at least 5 are needed"),
        ({"far": True}, r"demonstration \d starts with j2 = .*from the demonstrations' median start"),
    ],
)
def test_what_cannot_be_resampled_is_refused_naming_demonstration_row_and_value(change, message):
    with pytest.raises(ValueError, match=message):
        recording(**change).resample(ResampleOptions(), LIMITS)


def test_a_recording_that_never_moves_is_refused():
    t = np.linspace(0, 1, 50)
    rec = Recording.from_arrays([t, t], [np.zeros((50, 1)), np.zeros((50, 1))], ["j"])
    with pytest.raises(ValueError, match="demonstration 0 never moves faster than rest_speed"):
        rec.resample()


def test_resample_options_are_checked():
    for bad in ({"dt": 0.0}, {"rest_speed": -1.0}, {"max_gap": 0.001}, {"min_samples": 1}, {"limit_margin": -1.0}):
        with pytest.raises(ValueError):
            ResampleOptions(**bad)  # type: ignore[arg-type]


# -- ROS bags -------------------------------------------------------------------------
@pytest.fixture(scope="module", params=["ros1", "ros2"])
def bag(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp(request.param)
    times, q = session(DEMOS.trajectories, DEMOS.dt)
    ros2 = request.param == "ros2"
    return write_joint_states(folder / ("teach" if ros2 else "teach.bag"), times, q, DEMOS.joint_names, ros2=ros2)


def test_a_bag_gives_the_demonstrations_of_the_clean_recording(bag):
    rec = read_bags(bag, joint_names=DEMOS.joint_names)
    assert len(rec) == len(DEMOS) and rec.row_kind == "message"
    assert_same(rec.resample(), clean_recording().resample())


def test_a_bag_split_by_time_windows(bag):
    times, _ = session(DEMOS.trajectories, DEMOS.dt)
    starts = np.r_[0, np.flatnonzero(np.diff(times) > 1.0) + 1]
    windows = [[times[a] - times[0] - 0.01, times[a] - times[0] + 2 * REST + 1.0] for a in starts[:3]]
    rec = read_bags(bag, joint_names=DEMOS.joint_names, windows=windows)
    assert len(rec) == 3 and rec.demos[0].label.endswith("window 1")


def test_a_list_of_bags_and_a_folder_of_bags_give_one_demonstration_a_bag(tmp_path):
    for i, q in enumerate(DEMOS.trajectories[:3]):
        times, values = session([q], DEMOS.dt, seed=i)
        write_joint_states(tmp_path / f"demo_{i}.bag", times, values, DEMOS.joint_names)
    from_folder = read_bags(tmp_path, joint_names=DEMOS.joint_names)
    from_list = read_bags(sorted(tmp_path.glob("*.bag")), joint_names=DEMOS.joint_names)
    assert [d.label for d in from_folder.demos] == ["demo_0.bag", "demo_1.bag", "demo_2.bag"]
    assert_same(from_folder.resample(), from_list.resample(), tol=0.0)


def test_a_bag_is_split_at_rest_as_well_as_at_silence(tmp_path):
    # forward, rest 2 s, back: two demonstrations in one stretch of messages
    q = DEMOS.trajectories[0]
    there_and_back = np.vstack([q, np.repeat(q[-1:], 100, axis=0), q[::-1]])
    times, values = session([there_and_back], DEMOS.dt)
    rec = read_bags(write_joint_states(tmp_path / "b.bag", times, values, DEMOS.joint_names), joint_names=DEMOS.joint_names)
    assert len(rec) == 2


def test_bag_errors_name_the_bag_topic_and_joints(bag, tmp_path):
    with pytest.raises(
        ValueError, match=r"no topic '/arm/joint_states'; the bag has \['/joint_states \(sensor_msgs/msg/JointState\)'\]"
    ):
        read_bags(bag, topic="/arm/joint_states")
    with pytest.raises(ValueError, match=r"no JointState message has every joint of \['a1', 'elbow'\]"):
        read_bags(bag, joint_names=["a1", "elbow"])
    (tmp_path / "x.bag").write_bytes(b"#ROSBAG V2.0\nnot a bag")
    with pytest.raises(ValueError, match=r"x.bag: cannot read the bag"):
        read_bags(tmp_path / "x.bag")
    with pytest.raises(FileNotFoundError):
        read_bags(tmp_path / "missing.bag")


def task_file(folder: Path, demonstrations: str) -> Path:
    text = (EXAMPLES / "arm7.toml").read_text()
    text = text.replace('"../../urdf/', f'"{ROOT}/urdf/').replace('["../../urdf"]', f'["{ROOT}/urdf"]')
    text = text.replace('file = "arm7_demos.csv"         # columns demo, t, a1 ... a7 (the URDF\'s joint names)', demonstrations)
    path = folder / "task.toml"
    path.write_text(text)
    return path


def test_task_files_read_bags(bag, tmp_path):
    setup = load_task(task_file(tmp_path, f'file = "{bag}"\ntopic = "/joint_states"'))
    assert_same(setup.demonstrations, clean_recording().resample())
    assert setup.task.ds.dt == ResampleOptions().dt
    with pytest.raises(TaskFileError, match=r"\[demonstrations\] file: .*no topic '/x'"):
        load_task(task_file(tmp_path, f'file = "{bag}"\ntopic = "/x"'))
    with pytest.raises(TaskFileError, match=r"\[demonstrations\] topic: only for demonstrations from ROS bags"):
        load_task(task_file(tmp_path, f'file = "{EXAMPLES / "arm7_demos.csv"}"\ntopic = "/x"'))


def test_task_files_resample_a_jittered_csv(tmp_path):
    csv = jittered_csv(tmp_path / "jitter.csv")
    setup = load_task(task_file(tmp_path, f'file = "{csv}"\ndt = 0.02'))
    assert_same(setup.demonstrations, clean_recording().resample())
    with pytest.raises(TaskFileError, match=r"\[demonstrations\] rest_speed: expected a positive number"):
        load_task(task_file(tmp_path, f'file = "{csv}"\nrest_speed = -1.0'))


# -- hand poses -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def arm():
    return load_task(EXAMPLES / "arm7.toml").task.robot


def pose_csv(path: Path, arm, demos: list[np.ndarray], dt: float) -> Path:
    lines = ["demo,t,x,y,z,qx,qy,qz,qw"]
    for d, q in enumerate(demos):
        for n, row in enumerate(q):
            p, quat = arm.hand_pose(row)
            lines.append(f"{d},{n * dt!r}," + ",".join(repr(float(v)) for v in [*p, *quat]))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_hand_pose_demonstrations_reproduce_the_tools_orientation_at_every_sample(tmp_path, arm):
    demos = DEMOS.trajectories[:2]
    rec = read_hand_poses(pose_csv(tmp_path / "poses.csv", arm, demos, DEMOS.dt))
    joints = joint_recording(arm, rec, rest=demos[0][0])
    for d, target in zip(joints.demos, rec.demos, strict=True):
        for q, want in zip(d.positions, target.positions, strict=True):
            p, quat = arm.hand_pose(q)
            assert np.linalg.norm(p - want[:3]) < 2e-5
            # the angle between the orientations, from the quaternions' dot product
            angle = 2 * np.arccos(min(1.0, abs(float(quat @ want[3:]))))
            assert angle < 1e-4
        assert np.abs(np.diff(d.positions, axis=0)).max() < 0.1  # continuous from sample to sample


def test_orientation_ik_holds_a_tool_vertical_where_position_ik_lets_it_tilt(arm):
    q_goal = DEMOS.trajectories[0][-1]
    p, quat = arm.hand_pose(q_goal)
    down = arm.ik(p, DEMOS.trajectories[0][0], orientation=quat)
    assert down.reached and down.angle_residual is not None and down.angle_residual < 1e-5
    with pytest.raises(ValueError, match="orientation must be a quaternion"):
        arm.ik(p, orientation=[0.0, 0.0, 0.0, 0.0])


def test_bad_hand_pose_files_are_refused_with_the_line(tmp_path, arm):
    path = pose_csv(tmp_path / "poses.csv", arm, DEMOS.trajectories[:1], DEMOS.dt)
    lines = path.read_text().splitlines()
    lines[5] = ",".join(lines[5].split(",")[:5] + ["0.5", "0.5", "0.5", "0.9"])
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"demonstration 0, line 6: the quaternion .* has length"):
        read_hand_poses(path)
    far = tmp_path / "far.csv"
    far.write_text("demo,t,x,y,z\n0,0.0,3.0,0.0,0.0\n0,0.02,3.0,0.0,0.01\n")
    with pytest.raises(ValueError, match=r"demonstration 0, line 2: the hand cannot reach \[3.0, 0.0, 0.0\]"):
        joint_recording(arm, read_hand_poses(far))


def test_task_files_take_hand_pose_demonstrations(tmp_path, arm):
    path = pose_csv(tmp_path / "poses.csv", arm, DEMOS.trajectories, DEMOS.dt)
    rest = ", ".join(repr(float(v)) for v in DEMOS.trajectories[0][0])
    setup = load_task(task_file(tmp_path, f'file = "{path}"\nrest_posture = [{rest}]'))
    for got, want in zip(setup.demonstrations.trajectories, DEMOS.trajectories, strict=True):
        hands = arm.hand_position(got)
        assert np.abs(hands - arm.hand_position(want)).max() < 1e-4


# -- trajectories out -----------------------------------------------------------------
def test_exported_yaml_and_bags_read_back_with_rosbags_to_the_same_numbers(tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    from ruamel.yaml import YAML

    q = DEMOS.trajectories[0]
    t = DEMOS.dt * np.arange(len(q))
    jt = JointTrajectory.from_samples(DEMOS.joint_names, t, q, np.gradient(q, DEMOS.dt, axis=0))
    msg = YAML(typ="safe").load(jt.to_yaml(tmp_path / "t.yaml").read_text())
    assert msg["joint_names"] == DEMOS.joint_names and len(msg["points"]) == len(q)
    # the YAML's fields are the message definition's: rosbags builds and serialises it
    from reachrl.controllers.joint_trajectory import MSGTYPE, _build

    store = get_typestore(Stores.ROS2_HUMBLE)
    again = store.deserialize_cdr(store.serialize_cdr(_build(store, msg), MSGTYPE), MSGTYPE)
    np.testing.assert_array_equal(np.array([p.positions for p in again.points]), q)
    for k, p in enumerate(msg["points"]):
        assert p["positions"] == list(q[k]) and p["accelerations"] == list(jt.accelerations[k])
        assert p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"] == round(t[k] * 1e9)
    for name in ("t2", "t1.bag"):
        bag = jt.to_bag(tmp_path / name)
        with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            (con,) = reader.connections
            assert con.msgtype == "trajectory_msgs/msg/JointTrajectory"
            ((_, _, raw),) = list(reader.messages())
            m = reader.deserialize(raw, con.msgtype)
        assert list(m.joint_names) == DEMOS.joint_names
        np.testing.assert_array_equal(np.array([p.positions for p in m.points]), q)
        np.testing.assert_array_equal(np.array([p.velocities for p in m.points]), jt.velocities)
        np.testing.assert_array_equal(np.array([p.accelerations for p in m.points]), jt.accelerations)
        assert [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in m.points] == [round(x * 1e9) for x in t]
        with pytest.raises(FileExistsError):
            jt.to_bag(bag)


def test_the_commands_go_from_a_bag_to_an_exported_trajectory(tmp_path, capsys):
    """The worked example: a bag, demos inspect and import, learn, export."""
    import shutil

    from ruamel.yaml import YAML

    from reachrl.cli import main

    times, q = session(DEMOS.trajectories, DEMOS.dt)
    write_joint_states(tmp_path / "teach.bag", times, q, DEMOS.joint_names)
    text = (EXAMPLES / "teach.toml").read_text().replace('"../../urdf', f'"{ROOT}/urdf')
    text = text.replace("learners = 8", "learners = 2")
    (tmp_path / "teach.toml").write_text(text)
    assert main(["demos", "inspect", str(tmp_path / "teach.toml"), "--out", str(tmp_path / "insp")]) == 0
    out = capsys.readouterr().out
    assert "8 demonstration(s) of 7 joints (a1, a2, a3, a4, a5, a6, a7)" in out and "resampled to dt = 0.02 s" in out
    assert (tmp_path / "insp" / "demonstrations.png").is_file()
    assert (
        main(
            [
                "demos",
                "import",
                str(tmp_path / "teach.bag"),
                "--joints",
                ",".join(DEMOS.joint_names),
                "--out",
                str(tmp_path / "d.csv"),
            ]
        )
        == 0
    )
    imported = Recording.from_csv(tmp_path / "d.csv")
    assert len(imported) == 8 and imported.joint_names == DEMOS.joint_names
    assert_same(imported.resample(), clean_recording().resample())
    assert main(["demos", "import", str(tmp_path / "teach.bag"), "--out", str(tmp_path / "d.csv")]) == 2
    assert "d.csv exists; choose another --out" in capsys.readouterr().err
    assert main(["learn", str(tmp_path / "teach.toml"), "--out", str(tmp_path / "L"), "--no-progress", "--no-figures"]) == 0
    assert main(["export", str(tmp_path / "L"), "--format", "yaml"]) == 0
    msg = YAML(typ="safe").load((tmp_path / "L" / "trajectory.yaml").read_text())
    learned = JointTrajectory.load(tmp_path / "L")
    assert msg["joint_names"] == DEMOS.joint_names
    np.testing.assert_array_equal(np.array([p["positions"] for p in msg["points"]]), learned.positions)
    assert main(["export", str(tmp_path / "L"), "--format", "bag"]) == 0
    assert (tmp_path / "L" / "trajectory_bag" / "metadata.yaml").is_file()
    assert main(["export", str(tmp_path / "L"), "--format", "csv"]) == 0
    header = (tmp_path / "L" / "trajectory_full.csv").read_text().split("\n", 1)[0]
    assert header.endswith("a7_acceleration")
    shutil.rmtree(tmp_path / "L")


def test_task_start_and_goal_as_hand_poses(tmp_path, arm):
    q_goal = DEMOS.mean_goal()
    p, quat = arm.hand_pose(q_goal)
    pose = f"{{ position = [{', '.join(map(repr, map(float, p)))}], orientation = [{', '.join(map(repr, map(float, quat)))}] }}"
    path = task_file(tmp_path, 'file = "arm7_demos.csv"'.replace("arm7_demos.csv", str(EXAMPLES / "arm7_demos.csv")))
    path.write_text(path.read_text().replace('goal = "demonstrations"', f"goal = {pose}"))
    setup = load_task(path)
    got_p, got_q = arm.hand_pose(setup.task.goal)
    assert np.linalg.norm(got_p - p) < 2e-5 and 2 * np.arccos(min(1.0, abs(float(got_q @ quat)))) < 1e-4
    path.write_text(path.read_text().replace(f"goal = {pose}", "goal = { position = [3.0, 0.0, 0.0] }"))
    with pytest.raises(TaskFileError, match=r"\[task\] goal: the hand cannot reach that pose"):
        load_task(path)
    path.write_text(path.read_text().replace("goal = { position = [3.0, 0.0, 0.0] }", "goal = { place = [0.5, 0.0, 0.3] }"))
    with pytest.raises(TaskFileError, match=r"\[task\] goal position: missing"):
        load_task(path)


def test_task_files_take_a_list_and_a_folder_of_bags(tmp_path):
    folder = tmp_path / "bags"
    folder.mkdir()
    for i, q in enumerate(DEMOS.trajectories):
        times, values = session([q], DEMOS.dt, seed=i)
        write_joint_states(folder / f"demo_{i}.bag", times, values, DEMOS.joint_names)
    a = load_task(task_file(tmp_path, f'file = "{folder}"'))
    names = ", ".join(f'"{folder / f"demo_{i}.bag"}"' for i in range(len(DEMOS)))
    b = load_task(task_file(tmp_path, f"file = [{names}]"))
    assert_same(a.demonstrations, b.demonstrations, tol=0.0)
    assert len(a.demonstrations) == len(DEMOS)
    assert a.settings["inputs"]["demonstrations"] == b.settings["inputs"]["demonstrations"]
    with pytest.raises(TaskFileError, match=r"\[demonstrations\] file: a list of files must be ROS bags"):
        load_task(task_file(tmp_path, f'file = ["{EXAMPLES / "arm7_demos.csv"}", "{EXAMPLES / "arm7_demos.csv"}"]'))


def test_a_trajectory_that_is_not_finite_is_never_exported():
    q = np.zeros((3, 2))
    q[1, 1] = np.nan
    with pytest.raises(ValueError, match="positions are not finite at row 1: nothing is exported"):
        JointTrajectory.from_samples(["a", "b"], [0.0, 0.02, 0.04], q, np.zeros((3, 2)))
