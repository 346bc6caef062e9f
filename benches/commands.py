"""How long the commands take around the learning, on a task file (default:
the arm7 worked example), each run as a user runs it: a fresh process.

    python benches/commands.py [TASK.toml] [--repeat 3]

Prints, per command, the median wall time of ``--repeat`` runs beside the
target of the commands issue; for ``learn`` the time beyond the learning
itself (summary.json's ``wall_time_s``), with the figures off as by default;
then what a rerun on the finished folder costs, and one that adds the
figures (``--figures``: matplotlib's import and drawing, no learning). Each
``check`` without a stored model runs with an empty model store, the others
with the model stored.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "tasks" / "arm7.toml"


def timed(args: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("task", nargs="?", type=Path, default=EXAMPLE)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    cli = [sys.executable, "-m", "reachrl.cli"]
    rows: dict[str, list[float]] = {k: [] for k in ("import", "check, stored model", "check, no stored model")}
    rows |= {"learn, beyond learning": [], "learning (for reference)": [], "rerun, finished folder": []}
    rows |= {"rerun adding --figures": [], "view": []}
    with tempfile.TemporaryDirectory() as tmp:
        # the package's bytecode written once, as pip does on install
        subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "reachrl")], check=True)
        for i in range(args.repeat):
            store = Path(tmp) / f"store{i}"
            # bytecode cached, as in any installed package (PYTHONDONTWRITEBYTECODE would
            # time compiling the sources at every start instead)
            env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"} | {"REACHRL_CACHE": str(store)}
            rows["import"].append(timed([sys.executable, "-c", "import reachrl"], env))
            rows["check, no stored model"].append(timed([*cli, "check", str(args.task)], env))
            rows["check, stored model"].append(timed([*cli, "check", str(args.task)], env))
            out = Path(tmp) / f"out{i}"
            wall = timed([*cli, "learn", str(args.task), "--out", str(out), "--no-progress"], env)
            learning = json.loads((out / "summary.json").read_text())["wall_time_s"]
            rows["learn, beyond learning"].append(wall - learning)
            rows["learning (for reference)"].append(learning)
            rows["rerun, finished folder"].append(timed([*cli, "learn", str(args.task), "--out", str(out), "--no-progress"], env))
            figures = [*cli, "learn", str(args.task), "--out", str(out), "--no-progress", "--figures"]
            rows["rerun adding --figures"].append(timed(figures, env))
            rows["view"].append(timed([*cli, "view", str(out), "--out", str(Path(tmp) / f"view{i}.html")], env))
    targets = {
        "import": 0.25,
        "check, stored model": 1.0,
        "check, no stored model": 2.5,
        "learn, beyond learning": 1.5,
        "rerun, finished folder": 1.0,
        "view": 1.5,
    }
    print(f"{args.task.name}, {args.repeat} runs each, {platform.machine()} with {os.cpu_count()} cores")
    print(f"{'command':28s} {'median s':>9s} {'target s':>9s}")
    for name, times in rows.items():
        target = targets.get(name)
        mark = "" if target is None else ("  ok" if statistics.median(times) <= target else "  over")
        print(f"{name:28s} {statistics.median(times):9.2f} {'' if target is None else f'{target:9.2f}'}{mark}")


if __name__ == "__main__":
    main()
