"""The ``reachrl`` command line: a quick demonstration and the paper's experiments."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .catalogue import EXPERIMENT_TASKS, TaskName

if TYPE_CHECKING:
    from .config import Config

# The package's modules are imported inside the commands: --help and argument
# errors answer without loading numpy, scikit-learn or matplotlib.

DESCRIPTION = """\
reachrl: improve demonstrated robot reaching movements by reinforcement
learning (Guenter, Hersch, Calinon & Billard 2007), on any URDF arm.

  reachrl check TASK.toml  is a task file valid; is its movement blocked?
  reachrl learn TASK.toml  learn a way around the obstacles: a trajectory CSV
  reachrl view DIR         the arm in 3D, animated, in an HTML page
  reachrl demo box         one learner on the paper's box task, in seconds
  reachrl experiment fig7  a figure of the paper's section 3 (see below)
  reachrl report DIR       the result tables from experiment summaries

Every command writes its results (JSON summary, npz arrays) and figures (PNG
and PDF) to --out DIR, default ./results/<command>. Experiments save each
learner as it finishes: run the same command again to resume after Ctrl-C."""

EXPERIMENT_HELP = """\
experiments (the paper's section 3, synthetic demonstrations):
  fig7      box task, 12 runs each: Fig 6 (paths in 3D) and Fig 7 (reward
            curves, distance stop vs convergence stop), and RL alone
  fig8      box task, the plate moved over a 5 x 5 grid, 4 runs a point: Fig 8
  fig9      box task, RL alone, 23 starts x 22 runs: Figs 9, 10, 11
  fig15     box task, dynamical system + RL, same starts: Fig 15
  fig13     chess task, 23 starts x 11 runs: Figs 12, 13, 14
  variants  the paper's literal rules (per-step noise, plain step, freezing
            contact), each alone on the box task beside the defaults
  clearance beyond the paper: the box task when success also forbids
            sliding along the plate (5 mm clearance, with and without a
            contact term in the reward), 12 runs each
  convergence beyond the paper: the box task with the convergence stop for
            several weights of a reward term that scores the dynamical
            system's path, 12 runs each
  optimisers beyond the paper: PI-BB, PoWER and CMA-ES beside the NAC on
            the same tasks, rollouts and budget
  late-obstacle
            beyond the paper: obstacles the unlearned movement meets only
            after 60 % of its time, where gamma hands over to the attractor;
            fixed gamma, learned gamma and RL alone, 12 runs each
  all       all of the above, each under OUT/<name>"""


def _config(args: argparse.Namespace, task: TaskName) -> Config:
    from .config import ConfigError, default_config, load_config

    if args.config is None:
        return default_config(task)
    cfg = load_config(args.config, task=task)
    if cfg.task != task:
        raise ConfigError(f"{args.config} configures the {cfg.task} task, but this command runs the {task} task")
    return cfg


def _demo(args: argparse.Namespace) -> int:
    import numpy as np

    from . import tasks
    from .nac import learn
    from .results import write_json

    out = Path(args.out or "results/demo")
    t0 = time.perf_counter()
    if args.task == "ds":
        return _demo_ds(out)
    cfg = _config(args, args.task)
    task = tasks.box_task(config=cfg) if args.task == "box" else tasks.chess_task(start=tasks.chess_starts()[-1], config=cfg)
    build = time.perf_counter() - t0
    unlearned = task.rollout()
    res = learn(task, cfg.nac, seed=args.seed)
    hand_goal = task.hand_path(task.goal)[0]
    ds_hand_error = float(np.linalg.norm(task.hand_path(res.ds_trajectory.positions)[-1] - hand_goal))
    summary = {
        "command": f"demo {args.task}",
        "seed": args.seed,
        "success": res.success,
        "trials": res.trials,
        "updates": res.updates,
        "unlearned_final_distance_rad": unlearned.final_distance,
        "final_distance_rad": res.ds_trajectory.final_distance,
        "hand_distance_m": ds_hand_error,
        "learning_time_s": res.wall_time,
        "setup_time_s": build,
        "means": res.means,
    }
    write_json(out / f"demo_{args.task}.json", summary)
    res.save(out / f"demo_{args.task}.npz")  # every field; reachrl.LearningResult.load reads it
    from . import plots  # matplotlib only when a figure is drawn

    plots.fig6(task, task.hand_path(unlearned.positions), res.to_arrays(), None, path=out / f"demo_{args.task}")
    print(f"{args.task} task, mode {cfg.nac.mode}, seed {args.seed}")
    print(
        f"  unlearned movement ends {unlearned.final_distance:.3f} rad from the goal (blocked: {bool(unlearned.blocked.any())})"
    )
    print(
        f"  {'solved' if res.success else 'NOT solved'} after {res.trials} trials ({res.updates} updates) "
        f"in {1000 * res.wall_time:.1f} ms"
    )
    print(f"  learned movement ends {res.ds_trajectory.final_distance:.4f} rad / {1000 * ds_hand_error:.1f} mm from the goal")
    print(f"  saved {out / f'demo_{args.task}.json'} and {out / f'demo_{args.task}.png'}")
    return 0 if res.success else 1


def _demo_ds(out: Path) -> int:
    """One rollout of the unmodulated dynamical system on built-in defaults."""
    import numpy as np

    from .ds import DynamicalSystem
    from .results import write_json

    ds = DynamicalSystem(joint_limits=np.radians([[-90, 150], [-95, 0], [-90, 90], [-114, 0]]))
    start, goal = np.radians([40.0, -10.0, 0.0, -20.0]), np.radians([10.0, -40.0, 20.0, -80.0])
    traj = ds.rollout(start, goal)
    write_json(
        out / "demo_ds.json",
        {
            "command": "demo ds",
            "start": start,
            "goal": goal,
            "final_position": traj.final_position,
            "final_distance": traj.final_distance,
        },
    )
    print(
        f"DS rollout of {ds.n_samples - 1} steps ends {traj.final_distance:.5f} rad from the goal; saved {out / 'demo_ds.json'}"
    )
    return 0


def _experiment(args: argparse.Namespace) -> int:
    from . import experiments
    from .config import load_config
    from .nac import Interrupted

    out = Path(args.out or f"results/{args.name}")
    config = None
    if args.config is not None:
        # A file without `task = ...` configures the task the experiment runs.
        task = None if args.name == "all" else EXPERIMENT_TASKS[args.name]
        config = load_config(args.config, task=task)
        if args.name == "all":
            others = sorted(n for n, t in EXPERIMENT_TASKS.items() if t != config.task)
            print(
                f"reachrl: note: {args.config} configures the {config.task} task; "
                f"{', '.join(others)} run on their task's shipped settings",
                file=sys.stderr,
            )
    executor = None
    if args.dask:
        from .distributed import connect

        executor = connect(args.dask)
    t0 = time.perf_counter()
    try:
        summary = experiments.run(
            args.name,
            out,
            config,
            seed=args.seed,
            threads=args.threads,
            runs=args.runs,
            quick=args.quick,
            progress=not args.no_progress,
            executor=executor,
        )
    except Interrupted as exc:
        print(
            f"reachrl: interrupted ({exc}); finished learners are saved in {out}, run the same command to resume", file=sys.stderr
        )
        return 130
    finally:
        if executor is not None:
            executor.close()
    print(_describe(args.name, summary))
    print(f"  {time.perf_counter() - t0:.1f} s; results in {out}")
    return 0


def _describe(name: str, s: dict) -> str:
    def line(label: str, st: dict) -> str:
        return (
            f"  {label}: {st['solved']}/{st['runs']} solved, median {st['median_trials']:.0f}, "
            f"mean {st['mean_trials']:.0f} trials"
        )

    if name == "all":
        return "all experiments: " + ", ".join(f"{k} {v:.0f} s" for k, v in s["parts"].items())
    if name == "fig7":
        return "fig7 (box task)\n" + "\n".join(line(k, s[k]) for k in ("distance_stop", "convergence_stop", "rl_alone"))
    if name == "fig8":
        return f"fig8: {s['positions_mostly_solved']} of {s['valid_positions']} usable plate positions mostly solved"
    if name == "variants":
        return "variants (box task)\n" + "\n".join(line(k, v) for k, v in s["variants"].items())
    if name == "convergence":
        return "convergence (box task)\n" + "\n".join(line(f"w = {k}", v) for k, v in s["weights"].items())
    if name == "clearance":
        return "clearance (box task)\n" + "\n".join(line(k, v) for k, v in s["rules"].items())
    if name == "late-obstacle":
        return f"late-obstacle: {s['late_candidates']} late obstacles screened\n" + "\n".join(
            line(f"{g}, {m}", st) for g, per in s["groups"].items() for m, st in per.items()
        )
    if name == "optimisers":
        return "optimisers\n" + "\n".join(line(f"{g}, {m}", st) for g, per in s["groups"].items() for m, st in per.items())
    return f"{name}\n" + line("all starts", s["overall"])


def _check(args: argparse.Namespace) -> int:
    from .task_file import load_task
    from .task_learning import check_task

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
    if robot.ignored_mesh_links:
        print(f"                mesh geometry ignored on {robot.ignored_mesh_links}")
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
            f"(nearest obstacle: {rep.nearest_obstacle})"
        )
    else:
        print("    never blocked")
    if task.scene.forbidden:
        if rep.forbidden_steps:
            first = f"first at t = {rep.first_forbidden_time:.2f} s"
            print(f"    hand INSIDE a forbidden volume at {rep.forbidden_steps} samples, {first}")
        else:
            print("    hand never inside a forbidden volume")
    print(f"    clearance along it: {1000 * rep.min_clearance:.1f} mm at least (t = {rep.min_clearance_time:.2f} s)")
    ends = f"{rep.final_distance:.3f} rad / {1000 * rep.hand_distance:.1f} mm"
    print(f"    ends {ends} from the goal (success needs {setup.config.success_distance} rad)")
    if args.json:
        from .results import write_json

        write_json(args.json, {"task_file": str(setup.path), "unlearned": rep.to_dict(), "settings": setup.settings})
        print(f"  saved {args.json}")
    return 0


def _learn(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from .nac import Interrupted
    from .task_file import load_task
    from .task_learning import learn_task

    setup = load_task(args.task_file)
    if args.learners is not None:
        setup = replace(setup, learners=args.learners, settings={**setup.settings, "learners_override": args.learners})
    if args.seed is not None:
        setup = replace(setup, seed=args.seed, settings={**setup.settings, "seed_override": args.seed})
    if args.threads is not None:
        setup = replace(setup, threads=args.threads)
    out = Path(args.out or f"results/{setup.path.stem}")
    executor = None
    if args.dask:
        from .distributed import connect

        executor = connect(args.dask)
    try:
        s = learn_task(setup, out, progress=not args.no_progress, executor=executor, figures=not args.no_figures)
    except Interrupted as exc:
        print(
            f"reachrl: interrupted ({exc}); finished learners are saved in {out}, run the same command to resume", file=sys.stderr
        )
        return 130
    finally:
        if executor is not None:
            executor.close()
    b = s["best"]
    print(f"{setup.task.name}: {s['solved']} of {s['learners']} learners solved it, median {s['median_trials']:.0f} trials")
    print(
        f"  best: learner {s['best_learner']}, {'solved' if s['success'] else 'NOT solved'} in {b['trials']} trials; ends "
        f"{b['final_distance_rad']:.4f} rad / {1000 * b['hand_distance_m']:.1f} mm from the goal, "
        f"{b['blocked_steps']} blocked steps, clearance {1000 * b['min_clearance_m']:.1f} mm"
    )
    print(f"  {s['wall_time_s']:.1f} s; trajectory {out / 'trajectory.csv'}, summary {out / 'summary.json'}")
    return 0 if s["success"] else 1


def _view(args: argparse.Namespace) -> int:
    from .view import save_view, views_of

    views, title = views_of(args.result)
    out = Path(args.out or (Path(args.result) if Path(args.result).is_dir() else Path(args.result).parent) / "view.html")
    save_view(views, out, title=title)
    size = out.stat().st_size / 1e6
    print(f"wrote {out} ({len(views)} view{'s' if len(views) > 1 else ''}, {size:.1f} MB): open it in a browser")
    return 0


def _report(args: argparse.Namespace) -> int:
    from . import report
    from .results import write_text

    if args.copy_to:
        for path in report.copy_summaries(args.results, args.copy_to):
            print(f"  {path}")
        return 0
    summaries = report.load_summaries(args.results)
    if args.write or args.check:
        path = Path(args.write or args.check)
        if not path.is_file():
            raise FileNotFoundError(f"no markdown file {str(path)!r}")
        text = path.read_text()
        new = report.render(text, summaries)
        if args.check:
            if new != text:
                print(f"reachrl: {path} differs from the tables {args.results} gives; run with --write", file=sys.stderr)
                return 1
            print(f"{path} matches {args.results}")
            return 0
        write_text(path, new)
        print(f"wrote {path}")
        return 0
    for name, make in report.TABLES.items():
        print(f"<!-- report:{name} -->\n{make(summaries)}\n<!-- /report:{name} -->\n")
    return 0


class _Formatter(argparse.RawDescriptionHelpFormatter):
    pass


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="reachrl", description=DESCRIPTION, formatter_class=_Formatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser(
        "demo",
        help="one learner on a task, in seconds: prints a summary, saves JSON and a figure",
        description="Run one learner on a task with its shipped (or --config) settings and save the result.",
        formatter_class=_Formatter,
    )
    demo.add_argument(
        "task",
        choices=["box", "chess", "ds"],
        help="box: the box task; chess: the chess task from the right; ds: one rollout of the dynamical system",
    )
    demo.add_argument("--out", metavar="DIR", help="where results go (default ./results/demo)")
    demo.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    demo.add_argument("--config", metavar="FILE.toml", help="settings over the task's defaults (see reachrl/configs/)")
    demo.set_defaults(func=_demo)

    exp = sub.add_parser(
        "experiment",
        help="reproduce a figure of the paper's section 3",
        description="Run one of the paper's experiments and write its results and figures.",
        epilog=EXPERIMENT_HELP,
        formatter_class=_Formatter,
    )
    exp.add_argument("name", choices=[*EXPERIMENT_TASKS, "all"], metavar="NAME", help=", ".join(EXPERIMENT_TASKS) + " or all")
    exp.add_argument("--runs", type=int, metavar="N", help="learners per point (default: the paper's counts)")
    exp.add_argument("--threads", type=int, metavar="N", help="worker threads (default: all cores)")
    exp.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    exp.add_argument("--out", metavar="DIR", help="where results go (default ./results/NAME)")
    exp.add_argument("--config", metavar="FILE.toml", help="settings over the task's defaults")
    exp.add_argument("--quick", action="store_true", help="few runs, starts and trials: a quick look in seconds")
    exp.add_argument("--no-progress", action="store_true", help="no progress bars")
    exp.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run the learners on a Dask cluster: a scheduler's tcp://host:port, or local:N for N worker processes "
        "here (needs pip install 'reachrl[dask]'; see docs/distributed.md)",
    )
    exp.set_defaults(func=_experiment)

    check = sub.add_parser(
        "check",
        help="validate a task file and report whether its unlearned movement is blocked",
        description=(
            "Read a task file (robot, demonstrations, model, task, scene, learning; see examples/tasks/), fit the "
            "model and roll out the unlearned movement: where it is blocked, whether the hand enters a forbidden "
            "volume, and the arm's clearance along it. Exit 0 when the file is valid, 2 with the file, table and "
            "key named when it is not."
        ),
        formatter_class=_Formatter,
    )
    check.add_argument("task_file", metavar="TASK.toml", help="the task file")
    check.add_argument("--json", metavar="FILE.json", help="also write the report as JSON")
    check.set_defaults(func=_check)

    learn = sub.add_parser(
        "learn",
        help="learn a task file's movement around its obstacles: trajectory CSV, summary, figures",
        description=(
            "Fit the model, run the learners with a progress bar, and write to --out: summary.json (success, "
            "trials, final joint and hand distances, clearance, wall time, settings, version), trajectory.csv "
            "(the best learned movement: t, then each joint's position and velocity, named as in the URDF), "
            "model.npz (the fitted GMM), learners.npz (every learner's arrays) and the figures paths and joints "
            "(PNG, PDF). Each learner is saved as it finishes: run the same command again to resume. Exit 0 when "
            "the best learner solved the task, 1 when none did."
        ),
        formatter_class=_Formatter,
    )
    learn.add_argument("task_file", metavar="TASK.toml", help="the task file")
    learn.add_argument("--out", metavar="DIR", help="where results go (default ./results/<task file name>)")
    learn.add_argument("--learners", type=int, metavar="N", help="learners to run (default: [learning] learners, else 8)")
    learn.add_argument("--seed", type=int, help="random seed (default: [learning] seed, else 0)")
    learn.add_argument("--threads", type=int, metavar="N", help="worker threads (default: all cores)")
    learn.add_argument("--no-progress", action="store_true", help="no progress bar")
    learn.add_argument("--no-figures", action="store_true", help="skip the figures")
    learn.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run the learners on a Dask cluster (tcp://host:port or local:N; see docs/distributed.md)",
    )
    learn.set_defaults(func=_learn)

    view = sub.add_parser(
        "view",
        help="the arm in 3D, animated, in an HTML page that opens anywhere",
        description=(
            "Write a self-contained HTML page (plotly.js bundled: no network needed) that shows the arm as its "
            "collision shapes, the obstacles and forbidden volumes, and the unlearned, learned and modulation-only "
            "hand paths, with a slider and play buttons that move the arm along the learned or unlearned movement "
            "(blocked steps marked). RESULT is what demo (demo_box.npz), learn (its --out folder, or one "
            "runs/learner_*.npz) or experiment (its --out folder: a selector over starts, plate positions or rules) "
            "wrote."
        ),
        formatter_class=_Formatter,
    )
    view.add_argument("result", metavar="RESULT", help="a result .npz file or a results folder")
    view.add_argument("--out", metavar="FILE.html", help="where the page goes (default: view.html beside RESULT)")
    view.set_defaults(func=_view)

    rep = sub.add_parser(
        "report",
        help="the result tables of docs/results.md, from experiment summaries",
        description=(
            "Print (or write into a markdown file) the result tables made from the summary.json files of "
            "`reachrl experiment all`. The repository keeps those summaries under docs/results/."
        ),
        formatter_class=_Formatter,
    )
    rep.add_argument("results", metavar="DIR", help="a folder with <experiment>/summary.json for every experiment")
    what = rep.add_mutually_exclusive_group()
    what.add_argument("--write", metavar="FILE.md", help="regenerate the marked tables of FILE.md in place")
    what.add_argument("--check", metavar="FILE.md", help="exit 1 if the marked tables of FILE.md are not what DIR gives")
    what.add_argument("--copy-to", metavar="DIR2", help="copy the summaries of DIR to DIR2 (e.g. docs/results)")
    rep.set_defaults(func=_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    for name in ("runs", "threads", "learners"):
        v = getattr(args, name, None)
        if v is not None and v < 1:
            parser.error(f"--{name} must be at least 1, got {v}")
    if (getattr(args, "seed", 0) or 0) < 0:
        parser.error(f"--seed must be non-negative, got {args.seed}")
    try:
        return int(args.func(args))
    except (FileNotFoundError, ImportError, OSError) as exc:  # missing files, Dask missing or unreachable
        print(f"reachrl: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # ConfigError included
        print(f"reachrl: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
