"""Files and arguments that used to panic, abort, overwrite an input or
reuse stale results: each is now refused with a clear error, or handled."""

import json
import shutil
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

from reachrl import DynamicalSystem, NACConfig, Robot, URDFError, learn, load_task
from reachrl.cli import main
from reachrl.learning.run_store import RunStore
from reachrl.taskfile import TaskFileError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "tasks"

ARM = """<robot name="one"><link name="base"/>
<link name="arm"><collision><geometry><mesh filename="{mesh}"/></geometry></collision></link>
<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


def collada(
    triangles: str = 'count="4"', accessor: str = 'count="4" stride="3"', indices: str = "0 1 2 0 1 3 0 2 3 1 2 3"
) -> str:
    """A tetrahedron as COLLADA, with the given triangle count, accessor and indices."""
    return textwrap.dedent(f"""\
        <?xml version="1.0" encoding="utf-8"?>
        <COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
          <library_geometries><geometry id="g"><mesh>
            <source id="pos"><float_array id="pa" count="12">0 0 0 .1 0 0 0 .1 0 0 0 .1</float_array>
              <technique_common><accessor source="#pa" {accessor}>
                <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
              </accessor></technique_common></source>
            <vertices id="v"><input semantic="POSITION" source="#pos"/></vertices>
            <triangles {triangles}><input semantic="VERTEX" source="#v" offset="0"/><p>{indices}</p></triangles>
          </mesh></geometry></library_geometries>
          <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene>
          </library_visual_scenes><scene><instance_visual_scene url="#s"/></scene>
        </COLLADA>
        """)


def test_a_well_formed_collada_mesh_loads(tmp_path):
    (tmp_path / "m.dae").write_text(collada())
    robot = Robot.from_urdf_string(ARM.format(mesh="m.dae"), base_dir=tmp_path)
    assert robot.collision_links == ["arm"]


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        (collada(indices="0 1 2 0 1 99 0 2 3 1 2 3"), "the file is malformed"),  # an index past the vertices
        (collada(triangles="count='4000000000'"), 'count="4000000000"'),  # a 48 GB allocation
        (collada(accessor='count="400" stride="3"'), "the file is malformed"),  # more than the array holds
        (collada(accessor='count="4" stride="0"'), 'stride="0"'),
    ],
)
def test_malformed_collada_meshes_are_errors_without_a_panic(tmp_path, doc, message):
    """In a child process: the error names the file, the process neither
    aborts nor prints a panic."""
    (tmp_path / "m.dae").write_text(doc)
    code = textwrap.dedent(f"""\
        from reachrl import Robot, URDFError
        try:
            Robot.from_urdf_string({ARM.format(mesh="m.dae")!r}, base_dir={str(tmp_path)!r})
        except URDFError as exc:
            print(exc)
        """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "panicked" not in done.stderr and "PanicException" not in done.stderr
    assert "m.dae" in done.stdout and message in done.stdout


def test_a_mesh_that_is_a_device_or_a_folder_is_refused(tmp_path):
    (tmp_path / "folder.stl").mkdir()
    with pytest.raises(URDFError, match="is not a regular file"):
        Robot.from_urdf_string(ARM.format(mesh="folder.stl"), base_dir=tmp_path)


def test_a_critic_window_beyond_the_memory_budget_is_refused(blocked_reach):
    with pytest.raises(ValueError, match=r"h = 2147483647 .* at most 1073741824"):
        learn(blocked_reach, NACConfig(h=2_147_483_647))


@pytest.mark.parametrize("dt,duration", [(1e-300, 2.0), (1e-20, 2.0), (1e-7, 2.0), (0.02, 1e6)])
def test_a_sample_count_beyond_the_bound_is_refused(dt, duration):
    with pytest.raises(ValueError, match="a rollout has at most 1000000 samples"):
        DynamicalSystem(dt=dt, duration=duration, dof=2)


def test_a_task_file_with_a_tiny_step_names_the_table(tmp_path):
    task = copy_example(tmp_path)
    text = task.read_text().replace("[demonstrations]\n", "[demonstrations]\ndt = 1e-300\n", 1)
    task.write_text(text)
    with pytest.raises(TaskFileError, match=r"\[demonstrations\] dt"):
        load_task(task)


def test_rollouts_too_large_for_memory_raise_memory_error():
    """Under a 4 GB address-space limit, 2 000 000 rollouts (6.4 GB of
    positions) are a MemoryError, not an abort."""
    code = textwrap.dedent("""\
        import resource
        import numpy as np
        from reachrl import DynamicalSystem
        ds = DynamicalSystem(dof=4)
        starts = np.zeros((2_000_000, 4))
        u = np.zeros((ds.n_samples, 4))
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
        try:
            ds.rollout_many(starts, np.zeros(4), u)
        except MemoryError as exc:
            print("MemoryError", exc)
        """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "MemoryError" in done.stdout


def copy_example(tmp_path: Path) -> Path:
    """The worked example with its demonstrations and robot copied beside it."""
    shutil.copytree(ROOT / "urdf" / "arm7", tmp_path / "urdf" / "arm7")
    shutil.copy(EXAMPLE / "arm7_demos.csv", tmp_path / "arm7_demos.csv")
    text = (EXAMPLE / "arm7.toml").read_text().replace('"../../urdf', '"urdf').replace("learners = 8", "learners = 2")
    task = tmp_path / "task.toml"
    task.write_text(text)
    return task


def learn_args(task: Path, out: Path) -> list[str]:
    return ["learn", str(task), "--out", str(out), "--no-progress", "--no-figures"]


def test_resume_refuses_results_of_inputs_whose_contents_changed(tmp_path, capsys):
    task = copy_example(tmp_path)
    out = tmp_path / "out"
    assert main(learn_args(task, out)) == 0
    (out / "runs" / "learner_0001.npz").unlink()
    demos = tmp_path / "arm7_demos.csv"
    lines = demos.read_text().splitlines()
    rows = [line.split(",") for line in lines[1:]]
    for r in rows:
        r[2] = repr(float(r[2]) + 0.3)
    demos.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n")
    capsys.readouterr()
    assert main(learn_args(task, out)) == 2
    assert "demonstrations changed" in capsys.readouterr().err
    assert not (out / "runs" / "learner_0001.npz").exists()


def test_resume_refuses_results_of_a_changed_urdf(tmp_path, capsys):
    task = copy_example(tmp_path)
    out = tmp_path / "out"
    assert main(learn_args(task, out)) == 0
    urdf = tmp_path / "urdf" / "arm7" / "arm7.urdf"
    text = urdf.read_text()
    assert 'xyz="0 0 0.190"' in text
    urdf.write_text(text.replace('xyz="0 0 0.190"', 'xyz="0 0 0.210"', 1))  # a longer second link
    capsys.readouterr()
    assert main(learn_args(task, out)) == 2
    assert "urdf" in capsys.readouterr().err


def test_learn_never_writes_over_an_input_or_a_foreign_file(tmp_path, capsys):
    task = copy_example(tmp_path)
    (tmp_path / "arm7_demos.csv").rename(tmp_path / "trajectory.csv")
    task.write_text(task.read_text().replace('"arm7_demos.csv"', '"trajectory.csv"'))
    before = (tmp_path / "trajectory.csv").read_bytes()
    assert main(learn_args(task, tmp_path)) == 2
    assert "over an input of the task" in capsys.readouterr().err
    assert (tmp_path / "trajectory.csv").read_bytes() == before
    other = tmp_path / "other"
    other.mkdir()
    (other / "summary.json").write_text("{}")
    assert main(learn_args(task, other)) == 2
    assert "no settings.json" in capsys.readouterr().err
    assert (other / "summary.json").read_text() == "{}"


def test_a_damaged_stored_result_is_named_and_learned_again(tmp_path):
    task = copy_example(tmp_path)
    out = tmp_path / "out"
    assert main(learn_args(task, out)) == 0
    first = json.loads((out / "summary.json").read_text())
    damaged = out / "runs" / "learner_0001.npz"
    damaged.write_bytes(damaged.read_bytes()[:100])
    with pytest.warns(UserWarning, match=r"learner_0001\.npz is not a whole result"):
        assert main(learn_args(task, out)) == 0
    again = json.loads((out / "summary.json").read_text())
    assert [p["trials"] for p in again["per_learner"]] == [p["trials"] for p in first["per_learner"]]
    (out / "runs" / "learner_0000.npz").write_bytes(b"")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        assert not RunStore(out / "runs").has("learner_0000")
    assert any("learner_0000.npz" in str(w.message) for w in seen)


def test_view_opens_one_learner_of_a_learn_folder(tmp_path):
    from reachrl.viewer import views_of

    task = copy_example(tmp_path)
    out = tmp_path / "out"
    assert main(learn_args(task, out)) == 0
    views, _ = views_of(out / "runs" / "learner_0000.npz")
    assert list(views) == ["learner_0000"]
    assert main(["view", str(out / "runs" / "learner_0000.npz"), "--out", str(tmp_path / "v.html")]) == 0


def test_hostile_names_cannot_break_out_of_the_page(tmp_path):
    from reachrl import Box, Scene
    from reachrl.views.html import page, view

    setup = load_task(copy_example(tmp_path))
    hostile = "<!--<script></script><b>&amp;"
    task = setup.task
    scene = Scene([*task.scene.obstacles, Box((0.9, 0.9, 0.9), (0.01, 0.01, 0.01), name=hostile)])
    from dataclasses import replace

    text = page({hostile: view(replace(task, scene=scene))}, title=hostile)
    script = text[text.index("const VIEWS = ") :]
    assert "<!--" not in script and "</script><b>" not in script.split("</script>")[0]
    assert hostile not in text  # every occurrence escaped for its context
    data = json.loads(script[len("const VIEWS = ") : script.index(";\n")])
    names = [t.get("name") for t in data[hostile]["data"]]
    assert any(hostile in str(n) for n in names)  # the name itself reaches the page's legend


def test_demonstrations_outside_the_joint_limits_name_the_demonstration_line_and_joint(tmp_path):
    task = copy_example(tmp_path)
    demos = tmp_path / "arm7_demos.csv"
    lines = demos.read_text().splitlines()
    rows = [line.split(",") for line in lines[1:]]
    for r in rows:
        if float(r[1]) == 0.0:
            r[2] = "-3.0"  # a1 is limited to about +-2.97 rad
    demos.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n")
    message = r"\[demonstrations\] file: .*arm7_demos.csv: demonstration 0, line 2: joint a1 = -3 is outside its limits"
    with pytest.raises(TaskFileError, match=message):
        load_task(task)


def test_stored_inputs_are_tied_to_their_contents():
    setup = load_task(EXAMPLE / "arm7.toml")
    inputs = setup.settings["inputs"]
    assert sorted(inputs) == ["collision_geometry", "demonstrations", "task_file", "urdf"]
    assert all(len(v) == 64 for v in inputs.values())
    assert load_task(EXAMPLE / "arm7.toml").settings["inputs"] == inputs  # the same files, the same digests


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("learners = 2", "learners = 2\npibb = 3", r"\[learning\] pibb: settings for 'pibb', but method = 'nac'"),
        ("learners = 2", "learners = 2\nnac = 5", r"\[learning\] nac: the NAC's settings are the keys"),
        ("learners = 2", 'learners = 2\nmethod = "pibb"\npower = [1, 2]', r"\[learning\] power: settings for 'power'"),
        ("learners = 2", 'learners = 2\nmethod = "cmaes"\ncmaes = "x"', r"\[learning\] cmaes: expected a table"),
        (
            "learners = 2",
            'learners = 2\nmethod = "pibb"\nlearn_gamma = true\nds_weight = 1.0',
            r"\[learning\] method: learn_gamma",
        ),
        ("learners = 2", 'learners = 2\nmethod = "pibb"\nexploration = "step"', r"\[learning\] method: black-box methods"),
        ("n_components = 5", 'n_components = "bic"\nbic_range = [1, 60]', r"\[model\] bic_range: expected two integers"),
        ('start = "demonstrations"', 'start = "demonstrations"\nduration = 1e-9', r"\[task\] duration .*at least one time step"),
        ('start = "demonstrations"', 'start = "demonstrations"\nduration = 1e6', r"\[task\] duration .*at most 1000000 samples"),
    ],
)
def test_settings_that_were_dropped_unbounded_or_misattributed_are_refused_with_their_key(tmp_path, old, new, message):
    task = copy_example(tmp_path)
    text = task.read_text()
    assert old in text
    task.write_text(text.replace(old, new, 1))
    with pytest.raises(TaskFileError, match=message):
        load_task(task)


def test_a_summary_without_obstacles_is_strict_json(tmp_path):
    from reachrl._io import write_json

    path = write_json(tmp_path / "s.json", {"clearance": float("inf"), "x": [1.0, float("nan")]}, strict=True)
    assert json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}")) == {
        "clearance": None,
        "x": [1.0, None],
    }


def test_learn_prints_the_median_it_stores(tmp_path, capsys):
    task = copy_example(tmp_path)
    out = tmp_path / "out"
    assert main(learn_args(task, out)) == 0
    median = json.loads((out / "summary.json").read_text())["median_trials"]
    assert f"median {median:g} trials" in capsys.readouterr().out


def test_shapes_far_beyond_any_workspace_are_refused():
    from reachrl import Box

    with pytest.raises(ValueError, match="within 1e\\+06 m of the origin"):
        Box((1.3e154, 0.0, 0.0), (0.1, 0.1, 0.1))
    with pytest.raises(ValueError, match="at most 1e\\+06 m"):
        Box((0.0, 0.0, 0.0), (1e200, 0.1, 0.1))


@pytest.mark.parametrize("address", ["tls://127.0.0.1:1", "ucx://127.0.0.1:1"])
def test_a_dask_address_reachrl_cannot_use_is_a_clean_error(address, capsys, tmp_path):
    pytest.importorskip("distributed")
    assert main(learn_args(copy_example(tmp_path), tmp_path / "out") + ["--dask", address]) == 2
    assert address in capsys.readouterr().err


def test_files_that_are_not_what_they_claim_are_named(tmp_path):
    from reachrl import Demonstrations, LearningResult

    (tmp_path / "x.npz").write_text("not a zip")
    for load in (LearningResult.load, Demonstrations.load):
        with pytest.raises(ValueError, match=r"x\.npz: not a readable .*not an \.npz \(zip\) file"):
            load(tmp_path / "x.npz")
    task = copy_example(tmp_path)
    task.write_bytes(b'[robot]\nurdf = "\xff\xfe"\n')
    with pytest.raises(TaskFileError, match=r"task\.toml: not UTF-8 text"):
        load_task(task)
    task.write_text("a" + ".b" * 20_000 + " = 1\n")
    with pytest.raises(TaskFileError, match="20001 dotted parts"):
        load_task(task)
    task.write_text("a = " + "[" * 50_000 + "]" * 50_000 + "\n")
    with pytest.raises(TaskFileError, match="nested too deeply"):
        load_task(task)
    if Path("/dev/zero").exists():
        with pytest.raises(URDFError, match="is not a regular file"):
            Robot.from_urdf("/dev/zero")


def test_written_files_follow_the_umask(tmp_path):
    import os

    from reachrl._io import write_json

    old = os.umask(0o022)
    try:
        from reachrl import _io

        path = write_json(tmp_path / "s.json", {})
        assert (path.stat().st_mode & 0o777) == _io._CREATE_MODE == 0o644
    finally:
        os.umask(old)


def test_a_pool_wider_than_the_batch_gives_the_same_results(blocked_reach):
    from reachrl import learn_many

    cfg = NACConfig(max_trials=100)
    wide = learn_many(blocked_reach, cfg, runs=2, threads=4096, progress=False)
    one = learn_many(blocked_reach, cfg, runs=2, threads=1, progress=False)
    assert [r.trials for r in wide] == [r.trials for r in one]


def test_view_of_a_demo_redraws_the_task_of_its_config(tmp_path):
    from reachrl.viewer import views_of

    config = tmp_path / "c.toml"
    config.write_text("[nac]\nmax_trials = 40\n[ds]\nalpha = 12.0\n")
    main(["demo", "box", "--out", str(tmp_path), "--config", str(config)])
    stored = json.loads((tmp_path / "demo_box.json").read_text())
    assert stored["config_file"] == str(config.resolve())
    views, _ = views_of(tmp_path / "demo_box.npz")
    assert list(views) == ["demo box"]
    config.write_text("[nac]\nmax_trials = 40\n[ds]\nalpha = 1e9\n")  # the recorded file is read again
    with pytest.raises(ValueError, match="alpha"):
        views_of(tmp_path / "demo_box.npz")


def test_tampered_result_folders_are_clean_errors(tmp_path, capsys):
    from reachrl.viewer import views_of

    task = copy_example(tmp_path)
    out = tmp_path / "out"
    assert main(learn_args(task, out)) == 0
    settings, summary = (out / "settings.json").read_text(), (out / "summary.json").read_text()
    for file, text, message in [
        (
            "summary.json",
            summary.replace('"best_learner": 0', '"best_learner": null').replace('"best_learner": 1', '"best_learner": null'),
            "best_learner must be a learner index",
        ),
        ("settings.json", "[1, 2]", "expected a JSON object, got list"),
        ("settings.json", json.dumps({**json.loads(settings), "task_file": 3}), "task_file must be the task file's path"),
        ("summary.json", "{not json", "not JSON"),
    ]:
        (out / file).write_text(text)
        with pytest.raises(ValueError, match=message):
            views_of(out)
        assert main(["view", str(out)]) == 2
        (out / "settings.json").write_text(settings)
        (out / "summary.json").write_text(summary)
