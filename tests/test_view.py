"""The arm in 3D, animated, in a page that opens anywhere: the views of what
`demo`, `learn` and `experiment` write, opened by headless Chromium from a
file URL (no console error, a drawn canvas, a slider that moves the arm)."""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import reachrl
from reachrl.cli import main
from reachrl.views.html import ArmDrawing, save_view, shape_points, task_view, view

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "tasks" / "arm7.toml"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def learned():
    setup = reachrl.load_task(EXAMPLE)
    return setup.task, reachrl.learn(setup.task, setup.config, seed=0)


@pytest.mark.parametrize("which", ["arm7 meshes", "HOAP-3 capsules"])
def test_the_arm_is_drawn_as_its_collision_shapes(learned, which):
    """Every drawn vertex lies on the collision geometry: a 1 mm ball there
    touches the arm, and the drawing has one part per collision shape."""
    task, _ = learned
    robot = task.robot if which == "arm7 meshes" else reachrl.Robot.hoap3()
    q = task.start if which == "arm7 meshes" else np.radians([40.0, -20.0, 10.0, -60.0])
    arm = ArmDrawing(robot)
    assert len({link for link, _, _ in arm.parts}) == len(robot.collision_links)
    v = arm.vertices(q)
    rng = np.random.default_rng(0)
    for p in v[rng.choice(len(v), 25, replace=False)]:
        assert robot.in_collision(q, reachrl.Scene([reachrl.Sphere(center=p, radius=1e-3)]))
    assert not robot.in_collision(q, reachrl.Scene([reachrl.Sphere(center=v.max(0) + 0.01, radius=1e-3)]))


def test_shape_points_span_their_sizes():
    box = shape_points("box", [0.2, 0.4, 0.6])
    np.testing.assert_allclose(box.max(0) - box.min(0), [0.2, 0.4, 0.6])
    cap = shape_points("capsule", [0.05, 0.3])
    np.testing.assert_allclose(cap.max(0) - cap.min(0), [0.1, 0.1, 0.4], atol=1e-12)
    cyl = shape_points("cylinder", [0.05, 0.3])
    np.testing.assert_allclose(cyl[:, 2].max() - cyl[:, 2].min(), 0.3)
    with pytest.raises(ValueError, match="unknown shape kind"):
        shape_points("cone", [1.0])


def test_a_view_holds_the_paths_the_arm_and_its_frames(learned):
    task, result = learned
    fig = view(task, result)
    names = [t.name for t in fig.data]
    assert names[0] == "arm"
    assert "learned (DS)" in names and "unlearned (DS)" in names and "learned modulation alone" in names
    # each obstacle named with its clearance along the movement shown and its nearest link
    assert any(re.match(r"obstacles: table \(\d+\.\d mm, link\d\), block \(\d+\.\d mm, link\d\)", n) for n in names), names
    assert any(n.startswith("blocked steps, unlearned") for n in names)  # the unlearned movement runs into the block
    n = task.ds.n_samples
    assert [f.name for f in fig.frames][:2] == ["l0", "l1"] and len(fig.frames) == 2 * n
    hand = task.robot.hand_position(result.ds_trajectory.positions)
    learned_path = fig.data[names.index("learned (DS)")]
    np.testing.assert_allclose(
        np.column_stack([learned_path.x, learned_path.y, learned_path.z]), hand, atol=5e-4
    )  # drawn to 1 mm


def test_the_page_is_self_contained_and_small(learned, tmp_path):
    task, result = learned
    path = save_view(view(task, result), tmp_path / "view.html")
    text = path.read_text()
    assert "<script src=" not in text and "cdn" not in text.split("const VIEWS")[1].lower()
    assert path.stat().st_size < 8e6  # plotly.js (about 4.7 MB) and a 100-step result


def test_pages_can_share_plotly_js_or_take_it_from_the_cdn(learned, tmp_path):
    from plotly.offline import get_plotlyjs, get_plotlyjs_version

    task, result = learned
    fig = view(task, result)
    inline = save_view(fig, tmp_path / "inline.html").stat().st_size
    cdn = save_view(fig, tmp_path / "cdn.html", plotly_js="cdn")
    assert f'src="https://cdn.plot.ly/plotly-{get_plotlyjs_version()}.min.js"' in cdn.read_text()
    shared = [save_view(fig, tmp_path / "pages" / f"p{i}.html", plotly_js="file") for i in range(2)]
    assert (tmp_path / "pages" / "plotly.min.js").read_text() == get_plotlyjs()
    assert all('src="plotly.min.js"' in p.read_text() for p in shared)
    assert inline - shared[0].stat().st_size > 4e6  # the pages no longer carry plotly.js each
    with pytest.raises(ValueError, match="plotly_js must be one of"):
        save_view(fig, tmp_path / "x.html", plotly_js="web")
    if CHROMIUM is not None:  # the page with the shared file draws offline
        shot, log = _open(shared[1], "l0", tmp_path)
        assert (shot[..., :3] < 0.95).any(axis=-1).mean() > 0.02, log


def _open(page: Path, frame: str, tmp_path: Path) -> tuple[np.ndarray, str]:
    shot = tmp_path / f"shot_{frame}.png"
    cmd = [
        CHROMIUM,
        "--headless=new",
        "--no-sandbox",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--window-size=900,760",
        "--virtual-time-budget=20000",
        "--enable-logging=stderr",
        "--v=0",
        f"--screenshot={shot}",
        f"{page.as_uri()}#frame={frame}",
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    import matplotlib.image as mpimg

    return mpimg.imread(shot), run.stderr


@pytest.mark.skipif(CHROMIUM is None, reason="needs chromium (.ci/run installs Debian's package)")
def test_chromium_draws_the_view_and_the_slider_moves_the_arm(learned, tmp_path):
    task, result = learned
    page = save_view(view(task, result), tmp_path / "view.html")
    start, log = _open(page, "l0", tmp_path)
    later, _ = _open(page, f"l{task.ds.n_samples // 2}", tmp_path)
    console = [line for line in log.splitlines() if "CONSOLE" in line]
    assert not [line for line in console if "rror" in line or "Uncaught" in line], console
    drawn = (start[..., :3] < 0.95).any(axis=-1)
    assert drawn.mean() > 0.02  # not a blank page: axes, bodies and paths are drawn
    changed = np.abs(start[..., :3] - later[..., :3]).max(axis=-1) > 0.1
    assert changed.mean() > 0.001  # the arm moved between the two instants


def test_every_command_that_writes_results_can_be_viewed(tmp_path, capsys):
    assert main(["demo", "box", "--out", str(tmp_path / "demo")]) == 0
    assert main(["view", str(tmp_path / "demo" / "demo_box.npz")]) == 0
    assert (tmp_path / "demo" / "view.html").stat().st_size > 1e6
    out = tmp_path / "learn"
    assert main(["learn", str(EXAMPLE), "--out", str(out), "--learners", "1", "--no-progress", "--no-figures"]) == 0
    assert main(["view", str(out)]) == 0
    assert "1 view," in capsys.readouterr().out
    exp = tmp_path / "fig15"
    assert main(["experiment", "fig15", "--quick", "--runs", "1", "--no-progress", "--out", str(exp)]) == 0
    assert main(["view", str(exp), "--out", str(tmp_path / "sweep.html")]) == 0
    text = (tmp_path / "sweep.html").read_text()
    assert '<select id="pick">' in text and ">start 1<" in text and ">start 5<" in text
    assert main(["view", str(tmp_path / "nothing")]) == 2


def test_a_task_without_a_learner_shows_its_unlearned_movement(learned):
    task, _ = learned
    fig = view(task)
    assert [f.name for f in fig.frames][0] == "u0" and "learned (DS)" not in [t.name for t in fig.data]
    assert task_view(task).layout.sliders[0].steps[0].label == "0.00"


def test_the_axes_hold_every_obstacle():
    """The scene's axes range over every obstacle, not only the arm and the
    hand paths (the arm7 table's top, at z = 0, was cut off)."""
    from reachrl import load_task

    task = load_task(EXAMPLE).task
    fig = view(task)
    ranges = [fig.layout.scene[f"{a}axis"].range for a in "xyz"]
    for shape in task.scene.obstacles:
        lo = np.asarray(shape.center) - np.asarray(shape.size) / 2
        hi = np.asarray(shape.center) + np.asarray(shape.size) / 2
        for i, (a, b) in enumerate(ranges):
            assert a <= lo[i] and hi[i] <= b, (shape.name, "xyz"[i], (a, b), (lo[i], hi[i]))
