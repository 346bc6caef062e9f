"""The ``reachrl`` command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from .ds import DynamicalSystem
from .results import write_json

DESCRIPTION = """\
reachrl: improve demonstrated robot reaching movements by reinforcement
learning (Guenter, Hersch, Calinon & Billard 2007).

Every command writes its results (JSON, npz) and figures to --out DIR,
default ./results/<command>."""


def _demo_ds(args: argparse.Namespace) -> int:
    """A rollout of the unmodulated dynamical system on built-in defaults."""
    limits = np.radians([[-90, 150], [-95, 0], [-90, 90], [-114, 0]])
    ds = DynamicalSystem(alpha=16.0, beta=4.0, dt=0.02, duration=2.0, joint_limits=limits)
    start = np.radians([40.0, -10.0, 0.0, -20.0])
    goal = np.radians([10.0, -40.0, 20.0, -80.0])
    # A bell-shaped modulation that lifts the shoulder early in the movement.
    t = ds.times
    bump = np.exp(-0.5 * ((t - 0.5) / 0.2) ** 2)
    modulation = np.outer(bump, [-1.0, 0.0, 0.0, 0.0])
    traj = ds.rollout(start, goal, modulation)
    out = Path(args.out or "results/demo")
    summary = {
        "command": "demo ds",
        "start": start,
        "goal": goal,
        "final_position": traj.final_position,
        "final_distance": traj.final_distance,
        "steps": ds.n_samples - 1,
    }
    path = write_json(out / "demo_ds.json", summary)
    print(f"DS rollout of {ds.n_samples - 1} steps, 4 joints")
    print("  ended at (deg):", np.array2string(np.degrees(traj.final_position), precision=2))
    print("  goal     (deg):", np.array2string(np.degrees(goal), precision=2))
    print(f"  distance to goal: {traj.final_distance:.5f} rad")
    print(f"  saved {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="reachrl", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = sub.add_parser("demo", help="run one small example in seconds and save its result")
    demo.add_argument("task", choices=["ds"], help="ds: one rollout of the modulated dynamical system")
    demo.add_argument("--out", metavar="DIR", help="where results go (default ./results/demo)")
    demo.set_defaults(func=_demo_ds)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, FileNotFoundError) as exc:
        print(f"reachrl: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
