"""Side-by-side timings on the same inputs, in one run, on this machine.

    pip install -e ".[bench]"       # numba, for the compiled peer
    python benches/compare.py [--runs N] [--skip-sweep]

1. One rollout of the modulated dynamical system (the box task's movement,
   4 joints, 100 steps, free space): reachrl's Rust core through the public
   Python API, one call a rollout and 256 in one ``rollout_many`` call; the
   plain NumPy reference of the tests (a per-step loop); a NumPy
   implementation that advances 256 rollouts in lockstep with vectorised
   arrays (the best a NumPy user could do); and the same lockstep loop
   compiled with numba's ``@njit`` (benches/numba_peer.py), per rollout.
2. The same rollouts in the box task's scene (collision-tested every step),
   without the plate (a free path) and with it (blocked, sliding).
3. One NAC trial of the box task, the learner's unit of work: 256 noisy
   means around the demonstrated ones (the exploration of eq 15), each
   command rolled out alone in the box scene with collision and the slide
   contact, and scored (eq 16). reachrl scores them with ``score_many`` (the
   core's trial); the tests' NumPy reference runs the trial step by step
   (collision by the core); the NumPy peer (benches/numpy_peer.py) and the
   numba peer (benches/numba_peer.py) advance the 256 in lockstep, with
   their own forward kinematics and capsule-box distance from the URDF.
   All give the same rewards (checked here, and by tests/test_peers.py).
4. One box-task learner to success (ds+rl), and the Fig 9 sweep (23 starts,
   RL alone, up to 10 000 trials) with 1 and 2 threads (--runs learners a
   start; the paper's 22 takes minutes).

Every figure but the sweep's is one thread's: the core's own pool is held
to one worker (``RAYON_NUM_THREADS=1``) and numba compiles serial loops.
Prints a table of the figures and their ratios; docs/benchmarks.md quotes it.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

# before the core starts its pool: every figure but the sweep's is one thread's
os.environ["RAYON_NUM_THREADS"] = "1"

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
sys.path.insert(0, str(HERE))

import reference as ref  # noqa: E402

from reachrl import Scene, learn, learn_many  # noqa: E402
from reachrl._defaults import DEFAULTS  # noqa: E402
from reachrl.paper import tasks  # noqa: E402
from reachrl.paper.config import default_config  # noqa: E402

#: The paper's settings, as the box task's shipped config sets them (Figs 7-11).
PAPER_NAC = default_config("box").nac

import numpy_peer  # noqa: E402

try:
    import numba_peer
except ImportError:  # numba is the optional [bench] extra
    numba_peer = None  # type: ignore[assignment]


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


def trial_row(task) -> tuple:
    """One NAC trial of the box task, per trial: the core's ``score_many``,
    the tests' NumPy reference trial, and the numba peer in lockstep, on the
    same 256 noisy means (the same rewards, checked)."""
    cfg = PAPER_NAC.replace(ds_weight=0.0)  # the paper's trial
    core, native = task._core(cfg), cfg._core()
    b = task.basis
    mu, cov = np.asarray(b.mu), np.asarray(b.component_cov)
    chol = np.linalg.cholesky(0.5 * (cov + np.transpose(cov, (0, 2, 1))))
    P = 256
    thetas = np.ascontiguousarray(
        mu[None] + np.einsum("kij,pkj->pki", chol, np.random.default_rng(1).normal(size=(P, *mu.shape)))
    )
    ours = best_of(lambda: core.score_many(native, thetas), repeat=5) / P
    rewards = np.asarray(core.score_many(native, thetas))
    # the tests' reference trial: the same command, rolled out step by step, collision by the core
    lim = np.asarray(task.ds.joint_limits)
    ds_args = dict(alpha=task.ds.alpha, beta=task.ds.beta, dt=task.ds.dt, T=task.ds.duration, qmin=lim[:, 0], qmax=lim[:, 1])
    c1, c2, _ = DEFAULTS["reward"]["reach"]
    m1 = ref.modulation(b.h, b.c, mu)

    def reference_trial(theta):
        cmd = ref.modulation(b.h, b.c, theta)
        pos, _, _ = ref.rollout(task.start, task.goal, cmd, mode="modulation", blocks=lambda q: task.in_collision(q), **ds_args)
        sim = sum(np.linalg.norm(cmd[n] - m1[n]) for n in range(len(cmd) - 1))
        return -c1 * sim - c2 * np.linalg.norm(pos[-1] - task.goal)

    np.testing.assert_allclose([reference_trial(t) for t in thetas[:4]], rewards[:4], atol=1e-9)
    loop = best_of(lambda: [reference_trial(t) for t in thetas[:4]], repeat=3) / 4
    urdf = HERE.parent / "urdf" / "hoap3_right_arm.urdf"
    vectorised = numpy_peer.NumpyPeer(task, urdf, "chest", "hand", c1, c2)
    np.testing.assert_allclose(vectorised.score(thetas), rewards, atol=1e-9)
    batch = best_of(lambda: vectorised.score(thetas), repeat=3) / P
    jit = None
    if numba_peer is not None:
        peer = numba_peer.NumbaPeer(task, urdf, "chest", "hand", c1, c2)
        np.testing.assert_allclose(peer.score(thetas), rewards, atol=1e-9)
        jit = best_of(lambda: peer.score(thetas), repeat=5) / P
    return ("one NAC trial, box task (100 steps, collision, slide, reward)", ours, loop, batch, jit)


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
    jit = None
    if numba_peer is not None:
        args_free = (starts, goal, u, ds.alpha, ds.beta, ds.dt, ds.duration, lim[:, 0].copy(), lim[:, 1].copy())
        np.testing.assert_allclose(numba_peer.rollout_lockstep_free(*args_free)[0][:, -1], lockstep(*args_free), atol=1e-9)
        jit = best_of(lambda: numba_peer.rollout_lockstep_free(*args_free), repeat=7) / M
    rows.append(("rollout, 100 steps, free space: one call a rollout", rust, loop, batch, jit))
    many = best_of(lambda: ds.rollout_many(starts, goal, u), repeat=7) / M
    rows.append(("rollout, 100 steps, free space: rollout_many of 256", many, loop, batch, jit))
    clear = Scene(task.scene.obstacles[:3])  # table, torso, box: the path is free
    scene_rust = best_of(lambda: ds.rollout_many(starts, goal, u, robot=arm, scene=clear), repeat=5) / M
    rows.append(("rollout, 100 steps, box scene w/o plate (collision every step)", scene_rust, None, None, None))
    blocked = best_of(lambda: ds.rollout_many(starts, goal, u, robot=arm, scene=task.scene), repeat=5) / M
    rows.append(("rollout, 100 steps, box scene, blocked by the plate (slide)", blocked, None, None, None))
    rows.append(trial_row(task))
    learner = np.median([learn(task, PAPER_NAC, seed=s).wall_time for s in range(30)])
    rows.append(("box learner to success, ds+rl (median of 30, in-core time)", learner, None, None, None))

    print(
        f"machine: {platform.processor() or platform.machine()}, {platform.system()} {platform.release()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}, NumPy {np.__version__}, "
        f"numba {getattr(numba_peer, 'numba_version', 'not installed')}"
    )
    head = ("reachrl", "NumPy loop", "NumPy x256", "numba x256", "loop/ours", "batch/ours", "numba/ours")
    print(f"{'measure':64s}" + "".join(f"{h:>12s}" for h in head))
    for name, ours, *peers in rows:
        times = "".join(f"{v * 1e6:10.2f}us" if v is not None else f"{'-':>12s}" for v in [ours, *peers])
        ratios = "".join(f"{v / ours:11.1f}x" if v else f"{'-':>12s}" for v in peers)
        print(f"{name:64s}{times}{ratios}")

    if args.skip_sweep:
        return
    starts3 = tasks.box_starts()
    sweep_tasks = [tasks.box_task(start=s) for s in starts3 for _ in range(args.runs)]
    ids = list(range(len(sweep_tasks)))
    cfg = PAPER_NAC.replace(mode="rl")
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
