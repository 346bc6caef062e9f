"""Figures are drawn and saved as real image files."""

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
from problems import make_demos

from reachrl import GMR
from reachrl.views import paper_figures as plots


def test_fig3_has_two_panels_per_joint_and_saves_png_and_pdf(tmp_path):
    demos = make_demos(np.random.default_rng(0), n=5)
    model = GMR(n_components=4).fit(demos)
    fig = plots.fig3(demos, model, path=tmp_path / "fig3")
    assert len(fig.axes) == 2 * demos.dof
    # left panels hold one ellipse per component
    assert len(fig.axes[0].patches) == 4
    png, pdf = tmp_path / "fig3.png", tmp_path / "fig3.pdf"
    assert png.stat().st_size > 10_000 and pdf.stat().st_size > 5_000
    img = mpimg.imread(png)
    assert img.ndim == 3 and img.shape[0] > 300 and img.std() > 0.01  # not a blank image
    assert pdf.read_bytes().startswith(b"%PDF")


def test_fig4_and_fig5(tmp_path):
    f4 = plots.fig4(2.0, path=tmp_path / "fig4.png")
    y = f4.axes[0].lines[0].get_ydata()
    assert y[0] == 1.0 and y[-1] == 0.0
    f5 = plots.fig5(-1.0, 1.5, path=tmp_path / "fig5")
    y5 = f5.axes[0].lines[0].get_ydata()
    assert max(y5) == 1.0 and 0.03 < y5[0] < 0.04
    for name in ["fig4.png", "fig4.pdf", "fig5.png", "fig5.pdf"]:
        assert (tmp_path / name).stat().st_size > 1000


def test_the_task_figure_says_which_side_of_each_obstacle_the_path_passes():
    from dataclasses import replace

    from reachrl import Box, Scene, load_task
    from reachrl.views.task_figures import passing_notes, task_paths

    setup = load_task(Path(__file__).resolve().parents[1] / "examples" / "tasks" / "arm7.toml")
    task = setup.task
    traj = task.rollout()
    hands = task.robot.hand_position(traj.positions)
    mid = hands[len(hands) // 2]
    # a small box well below the middle of the path, and one well on its -x side
    below = Box(mid - [0.0, 0.0, 0.25], [0.04, 0.04, 0.04], name="below")
    aside = Box(mid - [0.25, 0.0, 0.0], [0.04, 0.04, 0.04], name="aside")
    notes = passing_notes(replace(task, scene=Scene([below, aside])), traj.positions)
    assert notes[0].startswith("learned path nearest below:") and notes[0].endswith("the hand above it")
    assert notes[1].endswith("the hand on its +x side")
    fig = task_paths(task, traj, traj)
    assert any("learned path nearest block" in t.get_text() for t in fig.texts)
