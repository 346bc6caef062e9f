"""The arm in 3D, animated, in a self-contained HTML page (plotly).

A view shows the arm as its collision shapes, the obstacles and forbidden
volumes, and the hand paths of the unlearned dynamical system, the learned
one and the learned modulation alone; a slider and play buttons move the
arm along the learned (or the unlearned) movement, with blocked steps
marked. The page bundles plotly.js, so it opens without a network. Several
scenarios (an experiment's starts or obstacle positions) share one page and
a selector.

:func:`view` draws a task with or without a learner's result and
:func:`save_view` writes the page; a figure displays inline in a notebook.
``reachrl view RESULT`` (:mod:`reachrl.viewer`) does the same for what
``demo``, ``learn`` and ``experiment`` saved.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _core
from .._io import write_text
from ..world.ds import Trajectory
from ..world.scene import Box, Capsule, Cylinder, Scene, Shape, Sphere, rotation

if TYPE_CHECKING:
    import plotly.graph_objects as go

    from ..learning.task import Task
    from ..world.robot import Robot

#: Coordinates are written with this many decimals (1 mm): the page stays small.
DECIMALS = 3
#: A drawn mesh hull keeps at most this many of its vertices (spread over it by
#: farthest-point sampling): the drawing's hull lies on the collision hull.
MAX_HULL_POINTS = 64
#: Colours of the paths and bodies.
COLOURS = {
    "unlearned": "#555555",
    "learned": "#1f77b4",
    "modulation": "#2ca02c",
    "blocked": "#d62728",
    "arm": "#8c8c9c",
    "obstacle": "#a0522d",
    "forbidden": "#d62728",
}


# -- convex bodies as triangle meshes ----------------------------------------
def _round_points(radius: float, z_half: float, caps: bool, around: int = 16, rings: int = 4) -> np.ndarray:
    """Points of a sphere (z_half 0), capsule (caps) or cylinder along z."""
    phi = np.linspace(0, 2 * np.pi, around, endpoint=False)
    circle = np.column_stack([np.cos(phi), np.sin(phi)])
    if not caps:
        return np.vstack([np.column_stack([radius * circle, np.full(around, z)]) for z in (-z_half, z_half)])
    pts = [np.array([[0, 0, -z_half - radius], [0, 0, z_half + radius]])]
    for a in np.linspace(0, np.pi / 2, rings, endpoint=False):
        for sign in (-1, 1):
            ring = np.column_stack([radius * np.cos(a) * circle, np.full(around, sign * (z_half + radius * np.sin(a)))])
            pts.append(ring)
    return np.vstack(pts)


def shape_points(kind: str, sizes: Sequence[float], points: Sequence[Sequence[float]] = ()) -> np.ndarray:
    """Points whose convex hull is the body, in its own frame (axis z).

    Returns
    -------
    (P, 3) array
    """
    if kind == "box":
        h = np.asarray(sizes, dtype=float) / 2
        return np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float) * h
    if kind == "sphere":
        return _round_points(sizes[0], 0.0, caps=True)
    if kind == "capsule":
        return _round_points(sizes[0], sizes[1] / 2, caps=True)
    if kind == "cylinder":
        return _round_points(sizes[0], sizes[1] / 2, caps=False)
    if kind == "hull":
        return _spread(np.asarray(points, dtype=float), MAX_HULL_POINTS)
    raise ValueError(f"unknown shape kind {kind!r}")


def _spread(points: np.ndarray, k: int) -> np.ndarray:
    """``k`` of ``points`` spread over them (farthest-point sampling from the first)."""
    if len(points) <= k:
        return points
    chosen = [0]
    dist = np.linalg.norm(points - points[0], axis=1)
    for _ in range(k - 1):
        chosen.append(int(np.argmax(dist)))
        dist = np.minimum(dist, np.linalg.norm(points - points[chosen[-1]], axis=1))
    return points[np.sort(chosen)]


def _hull_faces(points: np.ndarray) -> np.ndarray:
    """The triangles of the points' convex hull (the core's parry hull)."""
    return np.asarray(_core.convex_hull(np.ascontiguousarray(points, dtype=np.float64)), dtype=np.int64).reshape(-1, 3)


def _scene_body(shape: Shape) -> tuple[np.ndarray, np.ndarray]:
    """World points and hull faces of an obstacle or forbidden volume."""
    if isinstance(shape, Box):
        local, R = shape_points("box", shape.size), rotation(shape.rpy)
    elif isinstance(shape, Sphere):
        local, R = shape_points("sphere", [shape.radius]), np.eye(3)
    elif isinstance(shape, (Capsule, Cylinder)):
        kind = "capsule" if isinstance(shape, Capsule) else "cylinder"
        local, R = shape_points(kind, [shape.radius, shape.length]), rotation(shape.rpy)
    else:
        raise ValueError(f"cannot draw {type(shape).__name__}")
    return local @ R.T + np.asarray(shape.center), _hull_faces(local)


class ArmDrawing:
    """The arm's collision shapes as one triangle mesh, posed per configuration."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.parts: list[tuple[int, np.ndarray, np.ndarray]] = []  # (link, homogeneous local points, faces)
        faces, offset = [], 0
        for link, kind, sizes, local, points in robot._core.collision_shapes():
            pts = shape_points(kind, sizes, points)
            placed = np.column_stack([pts, np.ones(len(pts))]) @ np.asarray(local, dtype=float).reshape(4, 4).T
            self.parts.append((link, placed, _hull_faces(pts)))
            faces.append(_hull_faces(pts) + offset)
            offset += len(pts)
        self.faces = np.vstack(faces) if faces else np.zeros((0, 3), dtype=int)

    def vertices(self, q: np.ndarray) -> np.ndarray:
        """Every shape's points at ``q``, in the world frame, shape (V, 3)."""
        poses = self.robot.link_poses(q)
        if not self.parts:
            return np.zeros((0, 3))
        return np.vstack([(placed @ poses[link].T)[:, :3] for link, placed, _ in self.parts])


# -- the figure ------------------------------------------------------------------
def _r(a: np.ndarray) -> np.ndarray:
    """Coordinates rounded to ``DECIMALS`` as float32: plotly takes a NumPy
    array without checking it element by element (Python lists cost the
    view seconds) and writes it as a typed array, 4 bytes a number."""
    return np.round(np.asarray(a, dtype=float), DECIMALS).astype(np.float32)


def _mesh(points: np.ndarray, faces: np.ndarray, colour: str, opacity: float, name: str, legend: bool = True) -> go.Mesh3d:
    import plotly.graph_objects as go

    return go.Mesh3d(
        x=_r(points[:, 0]),
        y=_r(points[:, 1]),
        z=_r(points[:, 2]),
        i=faces[:, 0].tolist(),
        j=faces[:, 1].tolist(),
        k=faces[:, 2].tolist(),
        color=colour,
        opacity=opacity,
        name=name,
        showlegend=legend,
        flatshading=True,
        hoverinfo="name",
    )


def _path(hand: np.ndarray, colour: str, name: str, dash: str = "solid", width: float = 5) -> go.Scatter3d:
    import plotly.graph_objects as go

    return go.Scatter3d(
        x=_r(hand[:, 0]),
        y=_r(hand[:, 1]),
        z=_r(hand[:, 2]),
        mode="lines",
        line={"color": colour, "width": width, "dash": dash},
        name=name,
    )


def task_view(
    task: Task,
    learned: Trajectory | None = None,
    unlearned: Trajectory | None = None,
    modulation: Trajectory | None = None,
    title: str | None = None,
) -> go.Figure:
    """The view of ``task``: the arm, the scene and the hand paths, with the
    arm animated along ``learned`` (frames ``l0`` ...) and ``unlearned``
    (frames ``u0`` ...).

    Parameters
    ----------
    task : Task
        With its robot.
    learned, modulation : Trajectory, optional
        The learned means' dynamical-system and modulation-only rollouts.
    unlearned : Trajectory, optional
        The demonstrated means' rollout (default: ``task.rollout()``).

    Returns
    -------
    plotly.graph_objects.Figure
    """
    import plotly.graph_objects as go

    robot = task.robot
    if robot is None:
        raise ValueError(f"a view of task {task.name!r} needs its robot")
    unlearned = task.rollout() if unlearned is None else unlearned
    arm = ArmDrawing(robot)
    scene = task.scene or Scene()
    main = learned if learned is not None else unlearned
    traces: list[Any] = [_mesh(arm.vertices(main.positions[0]), arm.faces, COLOURS["arm"], 1.0, "arm")]
    shown: list[np.ndarray] = []  # every drawn body's points: the axes' range holds them all
    for group, colour, opacity in (("obstacles", COLOURS["obstacle"], 0.45), ("forbidden", COLOURS["forbidden"], 0.2)):
        bodies = [_scene_body(s) for s in getattr(scene, group)]
        shown += [p for p, _ in bodies]
        if bodies:
            offsets = np.cumsum([0] + [len(p) for p, _ in bodies[:-1]])
            pts = np.vstack([p for p, _ in bodies])
            faces = np.vstack([f + o for (_, f), o in zip(bodies, offsets)])
            label = "obstacles" if group == "obstacles" else "forbidden volumes"
            names = [s.name for s in getattr(scene, group)]
            if group == "obstacles" and robot.collision_links:
                # each obstacle's clearance along the movement shown, and its nearest link
                d = robot.link_distances(main.positions[1:], scene).min(axis=0)  # (links, obstacles)
                near = d.argmin(axis=0)
                links = robot.collision_links
                names = [f"{n} ({1000 * d[near[o], o]:.1f} mm, {links[near[o]]})" for o, n in enumerate(names)]
            traces.append(_mesh(pts, faces, colour, opacity, f"{label}: " + ", ".join(names)))
    paths = [("unlearned", unlearned, "dot")]
    if learned is not None:
        paths.append(("learned", learned, "solid"))
    if modulation is not None:
        paths.append(("modulation", modulation, "solid"))
    labels = {"unlearned": "unlearned (DS)", "learned": "learned (DS)", "modulation": "learned modulation alone"}
    for key, traj, dash in paths:
        hand = robot.hand_position(traj.positions)
        traces.append(_path(hand, COLOURS[key], labels[key], dash, 6 if key == "learned" else 3))
        blocked = np.flatnonzero(traj.blocked) + 1  # where the arm stood after each blocked step
        if len(blocked):
            traces.append(
                go.Scatter3d(
                    x=_r(hand[blocked, 0]),
                    y=_r(hand[blocked, 1]),
                    z=_r(hand[blocked, 2]),
                    mode="markers",
                    marker={"color": COLOURS["blocked"], "size": 3, "symbol": "x"},
                    name=f"blocked steps, {labels[key]} ({len(blocked)})",
                )
            )
    goal = robot.hand_position(task.goal)
    traces.append(
        go.Scatter3d(x=[goal[0]], y=[goal[1]], z=[goal[2]], mode="markers", marker={"color": "black", "size": 5}, name="goal")
    )

    frames: list[Any] = []
    steps: list[dict[str, Any]] = []
    movements = [("l", learned), ("u", unlearned)] if learned is not None else [("u", unlearned)]
    for prefix, traj in movements:
        for n, q in enumerate(traj.positions):
            v = arm.vertices(q)
            frames.append(
                go.Frame(name=f"{prefix}{n}", traces=[0], data=[go.Mesh3d(x=_r(v[:, 0]), y=_r(v[:, 1]), z=_r(v[:, 2]))])
            )
        if prefix == ("l" if learned is not None else "u"):
            steps = [
                {"method": "animate", "label": f"{traj.times[n]:.2f}", "args": [[f"{prefix}{n}"], _still()]}
                for n in range(len(traj.positions))
            ]
    step = float(main.times[1] - main.times[0]) if len(main.times) > 1 else task.ds.dt
    play = {"frame": {"duration": 1000 * step, "redraw": True}, "transition": {"duration": 0}, "fromcurrent": False}
    n_l = len(learned.positions) if learned is not None else 0
    buttons = []
    if learned is not None:
        buttons.append({"label": "▶ learned", "method": "animate", "args": [[f"l{n}" for n in range(n_l)], play]})
    buttons.append(
        {"label": "▶ unlearned", "method": "animate", "args": [[f"u{n}" for n in range(len(unlearned.positions))], play]}
    )
    pause: list[Any] = [None]  # plotly's way to stop an animation
    buttons.append({"label": "❚❚", "method": "animate", "args": [pause, _still()]})
    pts = np.vstack([robot.hand_position(t.positions) for _, t, _ in paths] + [arm.vertices(main.positions[0]), *shown])
    centre, half = (pts.max(0) + pts.min(0)) / 2, (pts.max(0) - pts.min(0)).max() / 2 + 0.05
    axes = {a: {"range": [centre[i] - half, centre[i] + half], "title": f"{a} [m]"} for i, a in enumerate("xyz")}
    layout = go.Layout(
        title=title or task.name,
        scene={"xaxis": axes["x"], "yaxis": axes["y"], "zaxis": axes["z"], "aspectmode": "cube"},
        legend={"x": 0, "y": 1},
        margin={"l": 0, "r": 0, "t": 40, "b": 0},
        updatemenus=[{"type": "buttons", "direction": "left", "x": 0.0, "y": 0.0, "xanchor": "left", "buttons": buttons}],
        sliders=[
            {"active": 0, "x": 0.25, "len": 0.75, "y": 0.0, "currentvalue": {"prefix": "t = ", "suffix": " s"}, "steps": steps}
        ],
        height=700,
    )
    return go.Figure(data=traces, layout=layout, frames=frames)


def _still() -> dict[str, Any]:
    return {"mode": "immediate", "frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}}


# -- the page ----------------------------------------------------------------------
_PAGE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{title}</title>
{plotly_script}
<style>body{{font-family:sans-serif;margin:8px}} #pick{{font-size:15px;margin:4px 0 8px}}</style>
</head><body>
<div>{picker}</div>
<div id="view" style="width:100%;height:720px"></div>
<script>
const VIEWS = {views};
const gd = document.getElementById("view");
function show(name) {{
  const v = VIEWS[name];
  return Plotly.react(gd, v.data, v.layout).then(() => Plotly.addFrames(gd, v.frames));
}}
// #frame=NAME (and #view=LABEL) open the page at that frame: a link to an instant.
const hash = new URLSearchParams(location.hash.slice(1));
const first = hash.get("view") || Object.keys(VIEWS)[0];
const pick = document.getElementById("pick");
if (pick) {{ pick.value = first; pick.onchange = () => show(pick.value); }}
show(first).then(() => {{
  const f = hash.get("frame");
  const done = () => {{ document.body.dataset.ready = "1"; }};
  const still = {{mode: "immediate", frame: {{duration: 0, redraw: true}}, transition: {{duration: 0}}}};
  if (f) Plotly.animate(gd, [f], still).then(done);
  else done();
}});
</script></body></html>
"""


#: Where a page takes plotly.js from: bundled in the page (self-contained,
#: the default), plotly's CDN (a small page that needs the network), or a
#: shared ``plotly.min.js`` beside the page (small pages that open offline).
PLOTLY_JS = ("inline", "cdn", "file")
#: The file ``plotly_js="file"`` writes beside the page.
PLOTLY_FILE = "plotly.min.js"


def _plotly_script(plotly_js: str) -> str:
    from plotly.offline import get_plotlyjs, get_plotlyjs_version

    if plotly_js == "inline":
        return f"<script>{get_plotlyjs()}</script>"
    if plotly_js == "cdn":
        return f'<script src="https://cdn.plot.ly/plotly-{get_plotlyjs_version()}.min.js" charset="utf-8"></script>'
    if plotly_js == "file":
        return f'<script src="{PLOTLY_FILE}" charset="utf-8"></script>'
    raise ValueError(f"plotly_js must be one of {list(PLOTLY_JS)}, got {plotly_js!r}")


def page(views: Mapping[str, go.Figure], title: str = "reachrl view", plotly_js: str = "inline") -> str:
    """An HTML page showing ``views`` (label -> figure) with a selector when
    there are several; plotly.js bundled (``plotly_js="inline"``, the
    default: the page opens anywhere), from plotly's CDN (``"cdn"``) or from
    a ``plotly.min.js`` beside the page (``"file"``).

    Returns
    -------
    str
    """
    from html import escape

    if not views:
        raise ValueError("a page needs at least one view")
    data = {}
    for label, fig in views.items():
        d = json.loads(fig.to_json())
        data[label] = {"data": d["data"], "layout": d["layout"], "frames": d.get("frames", [])}
    picker = ""
    if len(views) > 1:
        options = "".join(f'<option value="{escape(k)}">{escape(k)}</option>' for k in views)
        picker = f'<label>view: <select id="pick">{options}</select></label>'
    views_json = _script_json(json.dumps(data, separators=(",", ":")))
    return _PAGE.format(title=escape(title), plotly_script=_plotly_script(plotly_js), picker=picker, views=views_json)


def _script_json(text: str) -> str:
    """JSON text safe inside a ``<script>`` element: ``<``, ``>`` and ``&``
    (which start ``</script>``, ``<!--`` and entities) and the two line
    separators JavaScript does not allow in strings are written as escapes,
    which only occur inside JSON strings, so the data read back is the same."""
    for ch in "<>&\u2028\u2029":
        text = text.replace(ch, f"\\u{ord(ch):04x}")
    return text


def save_view(
    views: go.Figure | Mapping[str, go.Figure],
    path: str | os.PathLike[str],
    title: str = "reachrl view",
    plotly_js: str = "inline",
) -> Path:
    """Write the page of one figure or of several (label -> figure),
    atomically; with ``plotly_js="file"`` also ``plotly.min.js`` beside it
    (written once, kept when it is already plotly's).

    Returns
    -------
    Path
        The page written.
    """
    import plotly.graph_objects as go

    figures = {title: views} if isinstance(views, go.Figure) else dict(views)
    text = page(figures, title, plotly_js)
    if plotly_js == "file":
        from plotly.offline import get_plotlyjs

        shared = Path(path).parent / PLOTLY_FILE
        js = get_plotlyjs()
        if not shared.is_file() or shared.stat().st_size != len(js.encode()) or shared.read_text() != js:
            write_text(shared, js)
    return write_text(path, text)


# -- what the commands wrote ---------------------------------------------------
#: Frames per movement in a page of several views (a single view keeps every step).
FRAMES_PER_VIEW = 40


def _thin(traj: Trajectory, frames: int | None) -> Trajectory:
    if frames is None or len(traj.positions) <= frames:
        return traj
    keep = np.unique(np.linspace(0, len(traj.positions) - 1, frames).round().astype(int))
    blocked = np.array([traj.blocked[a:b].any() for a, b in zip(keep[:-1], keep[1:])])
    return Trajectory(traj.times[keep], traj.positions[keep], traj.velocities[keep], blocked, traj.goal)


def result_view(task: Task, result: Any, title: str, frames: int | None = None) -> go.Figure:
    """The view of one learner's result on its task.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    return task_view(
        task,
        learned=_thin(result.ds_trajectory, frames),
        unlearned=_thin(task.rollout(), frames),
        modulation=result.modulation_trajectory,
        title=title,
    )


def view(task: Task, result: Any = None, title: str | None = None) -> go.Figure:
    """The arm in 3D in ``task``'s scene, animated along the unlearned
    movement and, given a learner's ``result``, the learned one (it displays
    inline in a notebook; :func:`save_view` writes it as a page).

    Returns
    -------
    plotly.graph_objects.Figure
    """
    if result is None:
        return task_view(task, title=title)
    return result_view(task, result, title or f"{task.name}: {result.trials} trials")
