"""The commands of a user's task file, ``check`` and ``learn``, and ``view``
for any result."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .resumable import INTERRUPTED, run_resumably


def check(args: argparse.Namespace) -> int:
    from ..taskfile.load import load_task
    from ..taskfile.run import check_task

    setup = load_task(args.task_file)
    task, robot = setup.task, setup.task.robot
    assert robot is not None and task.scene is not None
    rep = check_task(setup)
    model = setup.model
    print(f"{args.task_file}: valid")
    print(
        f"  robot         {robot.name}: {robot.dof} joints ({', '.join(robot.joint_names)}), "
        f"{len(robot.collision_links)} links collision-tested, self-collision {'on' if robot.self_collision else 'off'}"
    )
    print(f"                tested: {', '.join(robot.collision_links) or 'none'}")
    for link, carrier, held in robot.attached_links:
        values = ", ".join(f"{j} = {v:g}" for j, v in held.items()) or "fixed joints"
        print(f"                {link} hangs off the chain: tested as carried by {carrier} ({values})")
    touching = dict(robot.base_touches(task.scene))
    for link in robot.base_links:
        why = f"touches {touching[link]} there, exempt" if link in touching else "clear of the scene"
        print(f"                not tested: {link} is fixed to the base and never moves ({why})")
    for link in robot.ignored_mesh_links:
        print(f"                not tested: {link}'s mesh geometry (ignore_meshes = true)")
    d = setup.demonstrations
    print(
        f"  demonstrations {len(d)}, each {d.mean_duration:.2f} s on average; model K = {model.n_components}; step {task.ds.dt} s"
    )
    print(
        f"  scene         {len(task.scene.obstacles)} obstacle(s) {[o.name for o in task.scene.obstacles]}, "
        f"{len(task.scene.forbidden)} forbidden volume(s)"
    )
    for label, q in (("start", task.start), ("goal", task.goal)):
        hand = robot.hand_position(q)
        clear = float(robot.distance(q, task.scene)) if task.scene.obstacles else float("inf")
        print(f"  {label:<13} hand at ({hand[0]:.3f}, {hand[1]:.3f}, {hand[2]:.3f}) m, clearance {1000 * clear:.1f} mm")
    print("  unlearned movement (the demonstrated means):")
    if rep.blocked_steps:
        print(
            f"    BLOCKED at {rep.blocked_steps} of {task.ds.n_samples - 1} steps, first at t = {rep.first_blocked_time:.2f} s "
            f"(nearest obstacle: {rep.nearest_obstacle}, to {rep.nearest_link})"
        )
    else:
        print("    never blocked")
    if task.scene.forbidden:
        if rep.forbidden_steps:
            first = f"first at t = {rep.first_forbidden_time:.2f} s"
            print(f"    hand INSIDE a forbidden volume at {rep.forbidden_steps} samples, {first}")
        else:
            print("    hand never inside a forbidden volume")
    for line in clearance_lines(rep.clearances):
        print(f"    {line}")
    ends = f"{rep.final_distance:.3f} rad / {1000 * rep.hand_distance:.1f} mm"
    print(f"    ends {ends} from the goal (success needs {success_rule(setup.config)})")
    if args.json:
        from .._io import write_json

        write_json(args.json, {"task_file": str(setup.path), "unlearned": rep.to_dict(), "settings": setup.settings}, strict=True)
        print(f"  saved {args.json}")
    return 0


def success_rule(config: Any) -> str:
    """The success test in words."""
    rule = f"{config.success_distance} rad in joint space"
    if config.hand_tolerance is not None:
        rule += f" and the hand within {1000 * config.hand_tolerance:g} mm"
    if config.settle:
        rule += ", at the end of the movement brought to rest"
    return rule


def clearance_lines(clearances: list[dict[str, Any]]) -> list[str]:
    """One line per obstacle and forbidden volume: the path's clearance, where and when, and the start's and goal's."""
    lines = []
    for c in clearances:
        p, a, b = c["path"], c["start"], c["goal"]
        what = "hand from forbidden" if c["kind"] == "forbidden" else "clearance to"
        lines.append(
            f"{what} {c['name']}: {1000 * p['distance_m']:.1f} mm ({p['link']}, t = {p['time_s']:.2f} s); "
            f"start {1000 * a['distance_m']:.1f} mm, goal {1000 * b['distance_m']:.1f} mm"
        )
    return lines


def learn(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..taskfile.load import load_task
    from ..taskfile.run import learn_task

    setup = load_task(args.task_file)
    if args.learners is not None:
        setup = replace(setup, learners=args.learners, settings={**setup.settings, "learners_override": args.learners})
    if args.seed is not None:
        setup = replace(setup, seed=args.seed, settings={**setup.settings, "seed_override": args.seed})
    if args.threads is not None:
        setup = replace(setup, threads=args.threads)
    out = Path(args.out or f"results/{setup.path.stem}")
    s = run_resumably(
        args.dask,
        out,
        lambda executor: learn_task(setup, out, progress=not args.no_progress, executor=executor, figures=args.figures),
    )
    if s is None:
        return INTERRUPTED
    b = s["best"]
    print(f"{setup.task.name}: {s['solved']} of {s['learners']} learners solved it, median {s['median_trials']:g} trials")
    print(
        f"  best: learner {s['best_learner']}, {'solved' if s['success'] else 'NOT solved'} in {b['trials']} trials; ends "
        f"{b['final_distance_rad']:.4f} rad / {1000 * b['hand_distance_m']:.1f} mm from the goal, "
        f"{b['blocked_steps']} blocked steps"
    )
    for line in clearance_lines(b["clearances"]):
        print(f"    {line}")
    print(f"  {s['wall_time_s']:.1f} s; trajectory {out / 'trajectory.csv'}, summary {out / 'summary.json'}")
    figures = ", ".join(str(out / f) for f in s["files"]["figures"] if f.endswith(".png"))
    print(f"  figures {figures}" if figures else f"  look at it: reachrl view {out} (or add --figures for PNG and PDF)")
    return 0 if s["success"] else 1


def view(args: argparse.Namespace) -> int:
    from ..viewer import views_of
    from ..views.html import save_view

    views, title = views_of(args.result)
    out = Path(args.out or (Path(args.result) if Path(args.result).is_dir() else Path(args.result).parent) / "view.html")
    save_view(views, out, title=title, plotly_js=args.plotly_js)
    size = out.stat().st_size / 1e6
    print(f"wrote {out} ({len(views)} view{'s' if len(views) > 1 else ''}, {size:.1f} MB): open it in a browser")
    return 0


def verify(args: argparse.Namespace) -> int:
    from .._io import write_json
    from ..taskfile.verify import verify as replay

    rep = replay(args.result)
    out = Path(args.out or Path(args.result) / "verify.json")
    print(f"{args.result}: replayed {rep.rows} rows in pybullet under position control")
    for o in rep.obstacles:
        where = (
            f"{1000 * o['distance_m']:.1f} mm ({o['link']}, t = {o['time_s']:.2f} s)"
            if o["distance_m"] is not None
            else "> 500 mm"
        )
        touched = (
            f"; CONTACT at {len(o['contacts'])} rows, first t = {o['contacts'][0]['time_s']:.2f} s {o['contacts'][0]['links']}"
            if o["contacts"]
            else ""
        )
        print(f"  {o['name']:<12} closest {where}{touched}")
    print(f"  tracking error at most {rep.tracking_error:.2e} rad")
    if rep.limit_violations:
        first = rep.limit_violations[0]
        what = f"{first['joint']} {first['what']} {first['value']:.4g} beyond {first['limit']:.4g}"
        print(f"  {len(rep.limit_violations)} row(s) beyond a limit; first row {first['row']}: {what}")
    else:
        print("  every row within the joints' position, velocity and acceleration limits")
    write_json(out, {"result": str(args.result), **rep.to_dict()}, strict=True)
    print(f"  {'OK' if rep.ok else 'NOT OK'}; report {out}")
    return 0 if rep.ok else 1
