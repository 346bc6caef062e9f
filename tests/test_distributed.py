"""Learners on a Dask cluster: a local cluster of worker processes on
loopback gives the local run's results bit for bit, a worker killed mid-sweep
changes nothing, and an unreachable scheduler is a clear error."""

import json
import os
import pickle
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from reachrl import LearningResult, NACConfig, learn, learn_many
from reachrl.cli import main
from reachrl.learning.distributed import chunks, connect

distributed = pytest.importorskip("distributed")  # a declared test dependency; skipped only without the extra

CFG = NACConfig(mode="rl", max_trials=300)


@pytest.fixture(scope="module")
def client():
    c = connect("local:2")
    yield c
    c.close()
    c.cluster.close()


def same(a, b):
    assert (a.trials, a.updates, a.success) == (b.trials, b.updates, b.success)
    np.testing.assert_array_equal(a.rewards, b.rewards)
    np.testing.assert_array_equal(a.means, b.means)
    np.testing.assert_array_equal(a.ds_trajectory.positions, b.ds_trajectory.positions)


def test_tasks_and_configs_travel_to_another_process_unchanged(blocked_reach):
    task, cfg = pickle.loads(pickle.dumps((blocked_reach, CFG)))
    assert cfg == CFG
    same(learn(task, cfg, seed=4, learner=2), learn(blocked_reach, CFG, seed=4, learner=2))


def test_chunks_cover_every_learner_once():
    for n, workers, size in [(10, 2, None), (7, 3, 2), (1, 4, None)]:
        got = [i for r in chunks(n, workers, size) for i in r]
        assert got == list(range(n))
    with pytest.raises(ValueError, match="chunk_size"):
        chunks(5, 1, 0)


def test_a_local_cluster_gives_the_local_results_bit_for_bit(client, blocked_reach):
    local = learn_many(blocked_reach, CFG, runs=10, seed=3, progress=False)
    seen = []
    remote = learn_many(
        blocked_reach, CFG, runs=10, seed=3, progress=False, executor=client, chunk_size=3, on_result=lambda i, r: seen.append(i)
    )
    assert sorted(seen) == list(range(10))
    for a, b in zip(local, remote, strict=True):
        same(a, b)


def test_a_worker_killed_mid_sweep_changes_nothing(blocked_reach):
    c = connect("local:2")
    try:
        cfg = CFG.replace(max_trials=600)
        pids = list(c.run(os.getpid).values())
        killed = []

        def kill_one(i, result):
            if not killed:  # the other worker is still inside its chunk
                killed.append(pids[0])
                os.kill(pids[0], signal.SIGKILL)

        remote = learn_many(blocked_reach, cfg, runs=16, seed=5, progress=False, executor=c, chunk_size=2, on_result=kill_one)
        assert killed
        local = learn_many(blocked_reach, cfg, runs=16, seed=5, progress=False)
        assert len(remote) == 16
        for a, b in zip(local, remote, strict=True):
            same(a, b)
    finally:
        c.close()
        c.cluster.close()


def test_an_unreachable_scheduler_is_a_clear_error(capsys):
    t0 = time.perf_counter()
    with pytest.raises(OSError, match="no Dask scheduler answered at 'tcp://127.0.0.1:9'"):
        connect("tcp://127.0.0.1:9", timeout=2)
    assert time.perf_counter() - t0 < 30  # not a hang
    assert main(["experiment", "fig7", "--quick", "--dask", "tcp://127.0.0.1:9", "--out", "/nonexistent/x"]) == 2
    assert "no Dask scheduler" in capsys.readouterr().err
    with pytest.raises(ValueError, match="local:N"):
        connect("local:none")


def test_an_experiment_on_a_cluster_is_stored_as_a_local_one(tmp_path):
    args = ["experiment", "fig15", "--quick", "--runs", "1", "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "local")]) == 0
    assert main([*args, "--out", str(tmp_path / "dask"), "--dask", "local:2"]) == 0
    a = json.loads((tmp_path / "local" / "summary.json").read_text())
    b = json.loads((tmp_path / "dask" / "summary.json").read_text())
    assert [p["mean_trials"] for p in a["per_start"]] == [p["mean_trials"] for p in b["per_start"]]
    assert sorted(p.name for p in (tmp_path / "dask" / "runs").iterdir()) == sorted(
        p.name for p in (tmp_path / "local" / "runs").iterdir()
    )


def test_a_task_file_learned_on_a_cluster_gives_the_local_results(tmp_path):
    example = Path(__file__).resolve().parents[1] / "examples" / "tasks" / "arm7.toml"
    args = ["learn", str(example), "--learners", "2", "--no-progress", "--no-figures"]
    assert main([*args, "--out", str(tmp_path / "local")]) == 0
    assert main([*args, "--out", str(tmp_path / "dask"), "--dask", "local:2"]) == 0
    for name in ("learner_0000.npz", "learner_0001.npz"):
        a = LearningResult.load(tmp_path / "local" / "runs" / name)
        b = LearningResult.load(tmp_path / "dask" / "runs" / name)
        assert a.trials == b.trials
        np.testing.assert_array_equal(a.means, b.means)
    assert (tmp_path / "local" / "trajectory.csv").read_text() == (tmp_path / "dask" / "trajectory.csv").read_text()


def test_without_dask_the_option_says_how_to_install_it(monkeypatch, capsys, blocked_reach):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(ImportError, match=r"pip install 'reachrl\[dask\]'"):
        connect("local:2")
    assert main(["experiment", "fig7", "--quick", "--dask", "local:2", "--out", "/nonexistent/x"]) == 2
    assert "pip install 'reachrl[dask]'" in capsys.readouterr().err


@pytest.fixture()
def tcp_cluster(tmp_path):
    """A scheduler and one worker as separate processes on loopback, as a
    real cluster runs (not a LocalCluster inside this process)."""
    import subprocess
    import sys

    file = tmp_path / "scheduler.json"
    common = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(file)],
        **common,
    )  # fmt: skip
    worker = None
    try:
        for _ in range(200):
            if file.exists() and file.stat().st_size:
                break
            time.sleep(0.1)
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(file), "--nthreads", "1",
             "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"],
            **common,
        )  # fmt: skip
        client = distributed.Client(scheduler_file=str(file), timeout=30)
        client.wait_for_workers(1, timeout=60)
        yield client, worker
        client.close()
    finally:
        for p in (worker, scheduler):
            if p is not None:
                p.terminate()
                p.wait(timeout=30)


def test_ctrl_c_stops_the_running_chunks_of_a_tcp_cluster(tcp_cluster, blocked_reach):
    """After Ctrl-C the worker's running chunk stops (its process goes idle)
    and the next sweep on the same cluster runs at once."""
    import _thread
    import threading

    import psutil

    client, worker = tcp_cluster
    # a success test no learner passes: each runs its two million trials (minutes)
    endless = NACConfig(mode="rl", max_trials=2_000_000, success_distance=1e-12)
    timer = threading.Timer(3.0, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            learn_many(blocked_reach, endless, runs=2, seed=0, executor=client, threads=1, progress=False)
    finally:
        timer.cancel()
    proc = psutil.Process(worker.pid)
    busy = []
    for _ in range(20):  # up to 10 s for the chunk to see the flag
        before = sum(proc.cpu_times()[:2])
        time.sleep(0.5)
        busy.append(sum(proc.cpu_times()[:2]) - before)
        if busy[-1] < 0.1:
            break
    assert busy[-1] < 0.1, f"the worker still computes after Ctrl-C (CPU seconds per half second: {busy})"
    again = learn_many(blocked_reach, CFG, runs=1, seed=0, executor=client, threads=1, progress=False)
    same(again[0], learn(blocked_reach, CFG, seed=0, learner=0))


def _learn_two(task):  # a forked worker's job: module level, so it can be named
    return [r.trials for r in learn_many(task, NACConfig(max_trials=20), runs=2, threads=2, progress=False)]


def test_a_forked_process_starts_its_own_workers(blocked_reach):
    # the kept worker pools are inherited by a fork without their threads;
    # a forked worker that used them would wait forever
    import multiprocessing

    here = _learn_two(blocked_reach)
    with multiprocessing.get_context("fork").Pool(1) as forked:
        there = forked.apply_async(_learn_two, (blocked_reach,)).get(timeout=60)
    assert there == here
