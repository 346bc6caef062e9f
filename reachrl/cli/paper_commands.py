"""The commands of the paper's side: ``demo``, ``experiment`` and ``report``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..paper.catalogue import EXPERIMENT_TASKS, TaskName
from .resumable import INTERRUPTED, run_resumably

if TYPE_CHECKING:
    from ..paper.config import Config


def config_for(args: argparse.Namespace, task: TaskName) -> Config:
    from ..paper.config import ConfigError, default_config, load_config

    if args.config is None:
        return default_config(task)
    cfg = load_config(args.config, task=task)
    if cfg.task != task:
        raise ConfigError(f"{args.config} configures the {cfg.task} task, but this command runs the {task} task")
    return cfg


def demo(args: argparse.Namespace) -> int:
    import numpy as np

    from .._io import write_json
    from ..learning.entry import learn
    from ..paper import tasks

    out = Path(args.out or "results/demo")
    t0 = time.perf_counter()
    if args.task == "ds":
        return demo_ds(out)
    cfg = config_for(args, args.task)
    task = tasks.box_task(config=cfg) if args.task == "box" else tasks.chess_task(start=tasks.chess_starts()[-1], config=cfg)
    build = time.perf_counter() - t0
    unlearned = task.rollout()
    res = learn(task, cfg.nac, seed=args.seed)
    hand_goal = task.hand_path(task.goal)[0]
    ds_hand_error = float(np.linalg.norm(task.hand_path(res.ds_trajectory.positions)[-1] - hand_goal))
    summary = {
        "command": f"demo {args.task}",
        "config_file": None if args.config is None else str(Path(args.config).resolve()),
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
    from ..views import paper_figures as plots  # matplotlib only when a figure is drawn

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


def demo_ds(out: Path) -> int:
    """One rollout of the unmodulated dynamical system on built-in defaults."""
    import numpy as np

    from .._io import write_json
    from ..world.ds import DynamicalSystem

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


def experiment(args: argparse.Namespace) -> int:
    from ..paper.config import load_config
    from ..paper.experiments import registry as experiments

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
    t0 = time.perf_counter()
    summary = run_resumably(
        args.dask,
        out,
        lambda executor: experiments.run(
            args.name,
            out,
            config,
            seed=args.seed,
            threads=args.threads,
            runs=args.runs,
            quick=args.quick,
            progress=not args.no_progress,
            executor=executor,
        ),
    )
    if summary is None:
        return INTERRUPTED
    print(describe(args.name, summary))
    print(f"  {time.perf_counter() - t0:.1f} s; results in {out}")
    return 0


def describe(name: str, s: dict) -> str:
    def line(label: str, st: dict) -> str:
        return (
            f"  {label}: {st['solved']}/{st['runs']} solved, median {st['median_trials']:g}, mean {st['mean_trials']:.0f} trials"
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


def report(args: argparse.Namespace) -> int:
    from .._io import write_text
    from ..paper import report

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
