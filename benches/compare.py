"""Side-by-side timings on the same inputs, in one run, on this machine.

    python benches/compare.py [--runs N] [--skip-sweep]

1. One rollout of the modulated dynamical system (the box task's movement,
   4 joints, 100 steps, free space): reachrl's Rust core through the public
   Python API, one call a rollout and 256 in one ``rollout_many`` call; the
   plain NumPy reference of the tests (a per-step loop); and
   a NumPy implementation that advances 256 rollouts in lockstep with
   vectorised arrays (the best a NumPy user could do), per rollout.
2. The same rollouts in the box task's scene (collision-tested every step),
   without the plate (a free path) and with it (blocked, sliding).
3. One box-task learner to success (ds+rl), and the Fig 9 sweep (23 starts,
   RL alone, up to 10 000 trials) with 1 and 2 threads (--runs learners a
   start; the paper's 22 takes minutes).

Prints a table of the figures and their ratios; docs/benchmarks.md quotes it.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import reference as ref  # noqa: E402

from reachrl import NACConfig, Scene, learn, learn_many, tasks  # noqa: E402


def best_of(fn, repeat: int = 5, number: int = 1) -> float:
    """Smallest mean time of ``number`` calls over ``repeat`` rounds, seconds."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def lockstep(starts, goal, u, alpha, beta, dt, T, qmin, qmax):
    """The rollout of eq 8-14 for M rollouts at once (free space): arrays (M, s) per step."""
    xs = np.array(starts, dtype=float)
    vs = np.zeros_like(xs)
    mean, span = (qmin + qmax) / 2, qmax - qmin
    N = u.shape[0]
    for n in range(N - 1):
        g = ((T - n * dt) / T) ** 2
        acc = alpha * (-vs + beta * (goal - xs))
        vd = (1 - g) * (vs + acc * dt) + g * u[n]
        L = 1 - np.abs(np.arctanh(1.52 * (xs - mean) / span)) ** 10
        cand = np.clip(xs + L * vd * dt, qmin, qmax)
        vs = (cand - xs) / dt
        xs = cand
    return xs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=4, help="learners a start in the Fig 9 sweep (paper: 22)")
    ap.add_argument("--skip-sweep", action="store_true")
    args = ap.parse_args()

    task = tasks.box_task()
    ds, arm = task.ds, task.robot
    lim = ds.joint_limits
    u = task.modulation()
    start, goal = task.start, task.goal
    rows = []

    rust = best_of(lambda: ds.rollout(start, goal, u), repeat=7, number=200)
    loop = best_of(
        lambda: ref.rollout(start, goal, u, ds.alpha, ds.beta, ds.dt, ds.duration, lim[:, 0], lim[:, 1]), repeat=5, number=5
    )
    M = 256
    starts = np.tile(start, (M, 1)) + np.random.default_rng(0).normal(scale=1e-3, size=(M, 4))
    batch = best_of(lambda: lockstep(starts, goal, u, ds.alpha, ds.beta, ds.dt, ds.duration, lim[:, 0], lim[:, 1]), repeat=5) / M
    # same answers
    np.testing.assert_allclose(
        ds.rollout(start, goal, u).final_position,
        ref.rollout(start, goal, u, ds.alpha, ds.beta, ds.dt, ds.duration, lim[:, 0], lim[:, 1])[0][-1],
        atol=1e-12,
    )
    rows.append(("rollout, 100 steps, free space: one call a rollout", rust, loop, batch))
    many = best_of(lambda: ds.rollout_many(starts, goal, u), repeat=7) / M
    rows.append(("rollout, 100 steps, free space: rollout_many of 256", many, loop, batch))
    clear = Scene(task.scene.obstacles[:3])  # table, torso, box: the path is free
    scene_rust = best_of(lambda: ds.rollout_many(starts, goal, u, robot=arm, scene=clear), repeat=5) / M
    rows.append(("rollout, 100 steps, box scene w/o plate (collision every step)", scene_rust, None, None))
    blocked = best_of(lambda: ds.rollout_many(starts, goal, u, robot=arm, scene=task.scene), repeat=5) / M
    rows.append(("rollout, 100 steps, box scene, blocked by the plate (slide)", blocked, None, None))
    learner = np.median([learn(task, NACConfig(), seed=s).wall_time for s in range(30)])
    rows.append(("box learner to success, ds+rl (median of 30, in-core time)", learner, None, None))

    print(
        f"machine: {platform.processor() or platform.machine()}, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}"
    )
    print(f"{'measure':60s} {'reachrl':>12s} {'NumPy loop':>12s} {'NumPy x256':>12s} {'loop/ours':>10s} {'batch/ours':>10s}")
    for name, ours, a, b in rows:
        fmt = lambda v: f"{v * 1e6:10.1f}us" if v is not None else f"{'-':>12s}"
        ra = f"{a / ours:10.0f}" if a else f"{'-':>10s}"
        rb = f"{b / ours:10.1f}" if b else f"{'-':>10s}"
        print(f"{name:60s} {fmt(ours)} {fmt(a)} {fmt(b)} {ra} {rb}")

    if args.skip_sweep:
        return
    starts3 = tasks.box_starts()
    sweep_tasks = [tasks.box_task(start=s) for s in starts3 for _ in range(args.runs)]
    ids = list(range(len(sweep_tasks)))
    cfg = NACConfig(mode="rl")
    walls = {}
    for threads in (1, 2):
        t0 = time.perf_counter()
        res = learn_many(sweep_tasks, cfg, seeds=[0] * len(ids), learners=ids, threads=threads, progress=False)
        walls[threads] = time.perf_counter() - t0
    trials = sum(r.trials for r in res)
    print(
        f"Fig 9 sweep, 23 starts x {args.runs} runs, rl, max 10000: {trials} trials; "
        f"1 thread {walls[1]:.1f} s, 2 threads {walls[2]:.1f} s, speed-up {walls[1] / walls[2]:.2f}x; "
        f"{1e6 * walls[1] / trials:.0f} us a trial on one thread"
    )


if __name__ == "__main__":
    main()
