"""How long from "an obstacle is in the way" to "here is a clear movement":
the wall time of one call that returns a successful learner, median over
seeds, on the box task (package defaults) and on the Panda with its meshes
and a post on the path (the robot-grade defaults of task files,
``examples/tasks/make_panda.py``). Beside each other, in one run:

- ``learn``: one learner to success (the call the paper makes), on one
  thread, and on ``--threads`` threads, where its next trials run ahead on
  the spare ones (lanes; the same answer);
- ``learn(race=N)``: N learners advanced in parallel, each stopping once it
  can no longer be the first to succeed (fewest trials, ties to the lowest
  index: the answer does not depend on timing).

    python benches/clear_path.py [--seeds 20] [--threads 2] [--idle 0.2] [--around]

``--idle`` sleeps that many seconds before each call, as a user's single
call finds the machine (idle cores wake slowly on a VM). Prints a markdown
table for docs/benchmarks.md. ``--around`` times instead
what a call costs around its trials, on the box task: ``learn`` and races of
one and two with ``max_trials=2``, median of 40 calls each.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def tasks():  # type: ignore[no-untyped-def]
    import reachrl
    from reachrl.paper.tasks import box_task
    from reachrl.taskfile.load import load_task

    sys.path.insert(0, str(ROOT / "examples" / "tasks"))
    import make_panda

    out = {"box task": (box_task(), reachrl.NACConfig())}
    folder = Path(tempfile.mkdtemp())
    make_panda.main([str(folder)])
    setup = load_task(folder / "panda.toml")
    out["Panda, post, meshes"] = (setup.task, setup.config)
    return out


def main() -> None:
    import reachrl

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--idle", type=float, default=0.0, help="seconds idle before each call")
    ap.add_argument("--around", action="store_true", help="time a call around its trials (max_trials=2)")
    args = ap.parse_args()
    if args.around:
        around(args.threads)
        return
    rows = []
    for name, (task, config) in tasks().items():
        reachrl.learn(task, config, seed=999)  # warm: imports, pool start
        calls = (
            ("learn, 1 thread", None, 1),
            ("learn", None, args.threads),
            ("learn(race=2)", 2, args.threads),
            ("learn(race=8)", 8, args.threads),
        )
        for label, race, threads in calls:
            walls, trials, outside, updates, per_rollout, solved = [], [], [], [], [], 0
            for seed in range(args.seeds):
                time.sleep(args.idle)
                t0 = time.perf_counter()
                r = reachrl.learn(task, config, seed=seed, race=race, threads=threads)
                walls.append(time.perf_counter() - t0)
                outside.append(walls[-1] - r.wall_time)  # the call less the answer's own learning
                trials.append(r.trials)
                updates.append(r.updates)
                # trial 1's test and evaluation, the noisy trials, a test after each update, the last
                # evaluation (as one lane runs them)
                per_rollout.append(r.wall_time / (2 + (r.trials - 1) + r.updates + 1))
                solved += r.success
            row = (name, label, statistics.median(walls), statistics.median(outside), statistics.median(trials), solved)
            rows.append(row)
            print(
                f"{name}, {label}: median {1000 * row[2]:.1f} ms, {row[4]:g} trials, {statistics.median(updates):g} updates, "
                f"{1e6 * statistics.median(per_rollout):.0f} us a rollout of the answer, {solved}/{args.seeds}",
                flush=True,
            )
    print()
    machine = platform.processor() or platform.machine()
    print(f"{machine}, {args.threads} threads, {args.seeds} seeds, {args.idle:g} s idle before each call")
    print("| task | call | median wall | median wall less the answer's own | median trials of the answer | solved |")
    print("|---|---|---|---|---|---|")
    for name, label, wall, outside, trials, solved in rows:
        print(f"| {name} | `{label}` | {1000 * wall:.1f} ms | {1000 * outside:.2f} ms | {trials:g} | {solved}/{args.seeds} |")


def around(threads: int) -> None:
    """What a call costs besides its trials: two trials each, box task."""
    import dataclasses

    import reachrl
    from reachrl.paper.tasks import box_task

    task = box_task()
    config = dataclasses.replace(reachrl.NACConfig(), max_trials=2)
    reachrl.learn(task, config, seed=999)
    for label, race, th in (("learn", None, 1), ("learn(race=1)", 1, 1), ("learn(race=2)", 2, threads)):
        walls = []
        for seed in range(40):
            t0 = time.perf_counter()
            reachrl.learn(task, config, seed=seed, race=race, threads=th)
            walls.append(time.perf_counter() - t0)
        print(f"box task, max_trials=2, {label}: median {1000 * statistics.median(walls):.3f} ms", flush=True)


if __name__ == "__main__":
    main()
