"""The commands between a robot and reachrl: ``demos inspect`` and
``demos import`` for what was recorded, ``export`` for what goes back."""

from __future__ import annotations

import argparse
from pathlib import Path


def _source(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    """(robot or None, recording, demonstrations, how) of a task file, a CSV or bags."""
    from ..imitation.demos import Demonstrations
    from ..imitation.recording import Recording, ResampleOptions
    from ..recordings import rosbag

    path = Path(args.source)
    if path.suffix == ".toml":
        from ..taskfile.load import load_demonstrations

        robot, src = load_demonstrations(path)
        return robot, src.recording, src.demonstrations, src.how
    opts = ResampleOptions(dt=args.dt) if args.dt else ResampleOptions()
    if path.suffix == ".npz":
        demos = Demonstrations.load(path)
        rec = Recording.from_arrays(
            [demos.dt * __import__("numpy").arange(len(q)) for q in demos.trajectories],
            demos.trajectories,
            demos.joint_names,
            str(path),
        )
        return None, rec, demos, f"used as stored (one step of {demos.dt:.6g} s)"
    if path.suffix == ".csv":
        rec = Recording.from_csv(path)
        step = rec.uniform_step()
        if step is not None and not args.dt:
            return None, rec, rec.as_demonstrations(), f"used as recorded (one step of {step:.6g} s)"
    else:
        rec = rosbag.read_bags(path, args.topic, pause=args.pause, dt=opts.dt)
    how = f"resampled to dt = {opts.dt} s (positions interpolated linearly), rest trimmed "
    how += f"(fastest joint below {opts.rest_speed} rad/s)"
    return None, rec, rec.resample(opts), how


def inspect(args: argparse.Namespace) -> int:
    from .._io import write_json
    from ..recordings.inspect import inspect as report

    robot, rec, demos, how = _source(args)
    reports = report(rec, demos)
    print(f"{args.source}: {len(reports)} demonstration(s) of {len(rec.joint_names)} joints ({', '.join(rec.joint_names)})")
    print(f"  {how}")
    for r in reports:
        print(
            f"  {r.label}: {r.samples} samples over {r.duration:.2f} s at {r.rate:.1f} Hz (jitter {1000 * r.jitter:.3f} ms, "
            f"longest step {1000 * r.max_step:.1f} ms); {r.used_duration:.2f} s used"
        )
        print(f"    peak velocity     {' '.join(f'{v:7.3f}' for v in r.peak_velocity)}")
        print(f"    peak acceleration {' '.join(f'{a:7.3f}' for a in r.peak_acceleration)}")
        print(f"    range             {' '.join(f'[{lo:.2f}, {hi:.2f}]' for lo, hi in r.ranges)}")
    out = Path(args.out or "results/demos")
    if not args.no_figures:
        from ..views import demo_figures, drawing

        hands = [robot.hand_position(q) for q in demos.trajectories] if robot is not None else None
        demo_figures.demonstrations(
            demos.trajectories,
            demos.dt,
            demos.joint_names,
            [r.label for r in reports],
            hands,
            title=str(args.source),
            path=out / "demonstrations",
        )
        drawing.close_all()
        print(f"  figure {out / 'demonstrations.png'}")
    write_json(
        out / "demonstrations.json",
        {"source": str(args.source), "how": how, "demonstrations": [r.to_dict() for r in reports]},
        strict=True,
    )
    print(f"  report {out / 'demonstrations.json'}")
    return 0


def import_bag(args: argparse.Namespace) -> int:
    from .._io import write_text
    from ..recordings import rosbag

    joints = args.joints.split(",") if args.joints else None
    windows = [[float(x) for x in w.split(":")] for w in args.windows.split(",")] if args.windows else None
    rec = rosbag.read_bags(args.bag, args.topic, joints, pause=args.pause, windows=windows)
    out = Path(args.out)
    if out.exists() and not args.force:
        raise ValueError(f"{out} exists; choose another --out or pass --force")
    lines = [",".join(["demo", "t", *rec.joint_names])]
    for i, d in enumerate(rec.demos):
        t0 = d.times[0]
        lines.extend(
            f"{i},{float(t - t0)!r}," + ",".join(repr(float(v)) for v in q) for t, q in zip(d.times, d.positions, strict=True)
        )
    write_text(out, "\n".join(lines) + "\n")
    print(f"wrote {out}: {len(rec)} demonstration(s), {sum(len(d.times) for d in rec.demos)} samples of {rec.joint_names}")
    return 0


def export(args: argparse.Namespace) -> int:
    from ..controllers.joint_trajectory import DEFAULT_TOPIC, JointTrajectory

    traj = JointTrajectory.load(args.result)
    folder = Path(args.result) if Path(args.result).is_dir() else Path(args.result).parent
    default = {"csv": "trajectory_full.csv", "yaml": "trajectory.yaml", "bag": "trajectory_bag"}[args.format]
    out = Path(args.out) if args.out else folder / default
    written = traj.save(out, args.format, args.topic or DEFAULT_TOPIC)
    kind = "CSV" if args.format == "csv" else "trajectory_msgs/JointTrajectory"
    topic = f", topic {args.topic or DEFAULT_TOPIC}" if args.format == "bag" else ""
    print(
        f"wrote {written}: {len(traj.times)} points of {len(traj.joint_names)} joints over {traj.times[-1]:.2f} s ({kind}{topic})"
    )
    return 0
