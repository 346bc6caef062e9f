"""The ``reachrl`` command line's parser: every command, option and help text."""

from __future__ import annotations

import argparse

from ..paper.catalogue import EXPERIMENT_TASKS
from . import paper_commands, recording_commands, task_commands

DESCRIPTION = """\
reachrl: improve demonstrated robot reaching movements by reinforcement
learning (Guenter, Hersch, Calinon & Billard 2007), on any URDF arm.

  reachrl check TASK.toml  is a task file valid; is its movement blocked?
  reachrl learn TASK.toml  learn a way around the obstacles: a trajectory CSV
  reachrl view DIR         the arm in 3D, animated, in an HTML page
  reachrl demos inspect X  what recorded demonstrations hold (CSV, bag, task file)
  reachrl demos import BAG a ROS bag's joint states as a demonstration CSV
  reachrl verify DIR       replay it in pybullet: contacts, clearance, limits
  reachrl export DIR       the learned movement for a controller (YAML, bag, CSV)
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
    demo.set_defaults(func=paper_commands.demo)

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
    exp.set_defaults(func=paper_commands.experiment)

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
    check.set_defaults(func=task_commands.check)

    learn = sub.add_parser(
        "learn",
        help="learn a task file's movement around its obstacles: trajectory CSV, summary, figures",
        description=(
            "Fit the model, run the learners with a progress bar, and write to --out: summary.json (success, "
            "trials, final joint and hand distances, clearance, wall time, settings, version), trajectory.csv "
            "(the best learned movement: t, then each joint's position and velocity, named as in the URDF), "
            "model.npz (the fitted GMM) and learners.npz (every learner's arrays); with --figures also the figures "
            "paths and joints (PNG, PDF). Each learner is saved as it finishes: run the same command again to "
            "resume (or, on a finished folder, to add the figures). Look at the result with reachrl view DIR. "
            "Exit 0 when the best learner solved the task, 1 when none did."
        ),
        formatter_class=_Formatter,
    )
    learn.add_argument("task_file", metavar="TASK.toml", help="the task file")
    learn.add_argument("--out", metavar="DIR", help="where results go (default ./results/<task file name>)")
    learn.add_argument("--learners", type=int, metavar="N", help="learners to run (default: [learning] learners, else 8)")
    learn.add_argument("--seed", type=int, help="random seed (default: [learning] seed, else 0)")
    learn.add_argument("--threads", type=int, metavar="N", help="worker threads (default: all cores)")
    learn.add_argument("--no-progress", action="store_true", help="no progress bar")
    learn.add_argument(
        "--figures",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="also draw the figures paths and joints (PNG, PDF) once the results are safe: matplotlib, about 2 s more",
    )
    learn.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run the learners on a Dask cluster (tcp://host:port or local:N; see docs/distributed.md)",
    )
    learn.set_defaults(func=task_commands.learn)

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
    view.add_argument(
        "--plotly-js",
        choices=["inline", "cdn", "file"],
        default="inline",
        help="inline: plotly.js bundled, the page opens anywhere (default: 4.8 MB of plotly.js in every page); "
        "cdn: loaded from plotly's CDN (a small page that needs the network); file: a shared plotly.min.js beside "
        "the page (small pages, offline)",
    )
    view.set_defaults(func=task_commands.view)

    ver = sub.add_parser(
        "verify",
        help="replay a learned movement in pybullet: contacts, clearance per obstacle, tracking, limits",
        description=(
            "Replay the trajectory reachrl learn wrote (RESULT: its --out folder) in pybullet, on the same URDF with "
            "the same obstacles, under position control, the links off the chain (a gripper's fingers) held as the "
            "task holds them. Report per obstacle the closest link and distance and any contact of the whole robot, "
            "the largest tracking error, and every row beyond a joint's position, URDF velocity or the task's "
            "acceleration limit; write verify.json. Exit 0 when there is no contact and no row beyond a limit, 1 "
            "otherwise. Needs pip install 'reachrl[sim]'."
        ),
        formatter_class=_Formatter,
    )
    ver.add_argument("result", metavar="RESULT", help="a reachrl learn results folder")
    ver.add_argument("--out", metavar="FILE.json", help="where the report goes (default RESULT/verify.json)")
    ver.set_defaults(func=task_commands.verify)

    demos = sub.add_parser(
        "demos",
        help="look at recorded demonstrations, or import them from a ROS bag",
        description="Inspect recorded demonstrations before learning from them, or import a ROS bag's joint states.",
        formatter_class=_Formatter,
    )
    demos_sub = demos.add_subparsers(dest="demos_command", required=True, metavar="inspect|import")
    ins = demos_sub.add_parser(
        "inspect",
        help="per demonstration: duration, rate, jitter, resampling, joint ranges, peak velocities and accelerations",
        description=(
            "Read demonstrations as a task file would (SOURCE: a task file, whose [demonstrations] settings and robot "
            "are used; a demonstration CSV; a ROS bag, a ROS 2 bag folder or a folder of bags) and report, per "
            "demonstration, its duration, sampling rate and jitter, how it is made uniform, its joints' ranges and "
            "peak velocities and accelerations; write demonstrations.json and a figure of the joint curves (and, "
            "from a task file, the hand paths) to --out."
        ),
        formatter_class=_Formatter,
    )
    ins.add_argument("source", metavar="SOURCE", help="TASK.toml, demos.csv, teach.bag or a ROS 2 bag folder")
    ins.add_argument("--topic", default="/joint_states", help="a bag's sensor_msgs/JointState topic (default /joint_states)")
    ins.add_argument(
        "--pause", type=float, default=1.0, help="seconds of rest or silence between two demonstrations of a bag (default 1)"
    )
    ins.add_argument("--dt", type=float, help="resample to this step, s (default: a CSV at one step as it is, else 0.02)")
    ins.add_argument("--out", metavar="DIR", help="where the report and figure go (default ./results/demos)")
    ins.add_argument("--no-figures", action="store_true", help="skip the figure")
    ins.set_defaults(func=recording_commands.inspect)
    imp = demos_sub.add_parser(
        "import",
        help="a ROS bag's sensor_msgs/JointState messages as a demonstration CSV",
        description=(
            "Read the JointState messages of --topic from a ROS 1 bag, a ROS 2 bag folder, or a folder of bags (one "
            "demonstration a bag), split one bag at its pauses or --windows, and write them with their time stamps "
            "(header stamps, else receive times) as a CSV of columns demo, t, and one per joint, ready for a task "
            "file's [demonstrations] file (which resamples it)."
        ),
        formatter_class=_Formatter,
    )
    imp.add_argument("bag", metavar="BAG", help="teach.bag, a ROS 2 bag folder, or a folder of bags")
    imp.add_argument("--topic", default="/joint_states", help="the JointState topic (default /joint_states)")
    imp.add_argument("--joints", metavar="A,B,...", help="the joints to keep, in this order (default: the first message's)")
    imp.add_argument("--pause", type=float, default=1.0, help="seconds of rest or silence between demonstrations (default 1)")
    imp.add_argument("--windows", metavar="T0:T1,...", help="demonstrations as time windows, s from the bag's first message")
    imp.add_argument("--out", metavar="FILE.csv", required=True, help="the CSV to write")
    imp.add_argument("--force", action="store_true", help="replace --out if it exists")
    imp.set_defaults(func=recording_commands.import_bag)

    exp_traj = sub.add_parser(
        "export",
        help="the learned movement as a trajectory_msgs/JointTrajectory (YAML or bag) or CSV with accelerations",
        description=(
            "Read the trajectory reachrl learn wrote (RESULT: its --out folder or trajectory.csv) and write it for a "
            "controller: yaml, the JointTrajectory message as ros2 topic pub reads it; bag, that message in a new "
            "ROS 2 bag folder (or a ROS 1 bag when --out ends in .bag); csv, t and each joint's position, velocity "
            "and acceleration. Accelerations are the velocities' differences. Joint names are the URDF's."
        ),
        formatter_class=_Formatter,
    )
    exp_traj.add_argument("result", metavar="RESULT", help="a reachrl learn results folder, or its trajectory.csv")
    exp_traj.add_argument("--format", choices=["csv", "yaml", "bag"], default="yaml", help="csv, yaml or bag (default yaml)")
    exp_traj.add_argument(
        "--out",
        metavar="PATH",
        help="where it goes (default: trajectory.yaml, trajectory_bag or trajectory_full.csv beside RESULT)",
    )
    exp_traj.add_argument("--topic", help="the bag's topic (default /joint_trajectory_controller/joint_trajectory)")
    exp_traj.set_defaults(func=recording_commands.export)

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
    rep.set_defaults(func=paper_commands.report)
    return parser
