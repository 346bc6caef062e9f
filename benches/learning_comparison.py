"""Is the learning as good after a change to the engine? The speed issue's
comparison: Fig 7's three stops (12 learners each), the Fig 9 and Fig 15
sweeps (23 starts x 22) and the chess task (23 starts x 11), run by one
build and then by another, compared experiment by experiment: success
counts, and the trial counts by a one-sided Mann-Whitney U test at 1 %
(does the second build need more trials?).

    python benches/learning_comparison.py run OUT [--label NAME]
    python benches/learning_comparison.py compare BEFORE.json AFTER.json [--out FILE.json]

``run`` runs the experiments with the ``reachrl`` that Python imports (put
another build's package first on ``PYTHONPATH`` to run that one) into
``OUT`` and writes ``OUT/learners.json``: every learner's success and
trials, by experiment and group. ``compare`` prints a markdown table and,
with ``--out``, writes it as JSON (docs/results/learning_comparison.json).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

EXPERIMENTS = ("fig7", "fig9", "fig15", "fig13")
LEVEL = 0.01


def run(out: Path, label: str) -> None:
    """Runs the experiments into ``out`` and gathers their learners."""
    import numpy as np

    import reachrl
    from reachrl.cli import main as cli

    learners: dict[str, dict[str, list[tuple[bool, int]]]] = {}
    for name in EXPERIMENTS:
        folder = out / name
        cli(["experiment", name, "--out", str(folder), "--no-progress"])
        groups: dict[str, list[tuple[bool, int]]] = defaultdict(list)
        for path in sorted((folder / "runs").glob("*.npz")):
            group = path.stem.rsplit("_", 1)[0]  # "distance_003" -> "distance", "start07_012" -> "start07"
            with np.load(path) as run_file:
                groups[group].append((bool(run_file["success"]), int(run_file["trials"])))
        learners[name] = dict(groups)
    record = {"label": label, "package": str(Path(reachrl.__file__).parent), "learners": learners}
    (out / "learners.json").write_text(json.dumps(record, indent=1) + "\n")
    print(f"{sum(len(g) for e in learners.values() for g in e.values())} learners in {out / 'learners.json'}")


def compare(before_path: Path, after_path: Path, out: Path | None) -> None:
    """Success counts and a one-sided Mann-Whitney U test per experiment
    (Fig 7's stops apart: they are three different learnings)."""
    from scipy.stats import mannwhitneyu

    before, after = (json.loads(p.read_text()) for p in (before_path, after_path))
    rows = []
    for name in EXPERIMENTS:
        b, a = before["learners"][name], after["learners"][name]
        if sorted(b) != sorted(a):
            raise SystemExit(f"{name}: the two runs have different groups ({sorted(b)} and {sorted(a)})")
        parts = sorted(b) if name == "fig7" else [None]
        for part in parts:
            keys = [part] if part else sorted(b)
            tb = [t for k in keys for _, t in b[k]]
            ta = [t for k in keys for _, t in a[k]]
            if len(tb) != len(ta):
                raise SystemExit(f"{name}: {len(tb)} learners before and {len(ta)} after")
            sb = sum(s for k in keys for s, _ in b[k])
            sa = sum(s for k in keys for s, _ in a[k])
            # H1: the second build's trial counts are stochastically larger (worse)
            p = float(mannwhitneyu(ta, tb, alternative="greater").pvalue)
            rows.append(
                {
                    "experiment": name if part is None else f"{name} {part}",
                    "learners": len(tb),
                    "solved_before": sb,
                    "solved_after": sa,
                    "identical_trials": tb == ta,
                    "median_trials_before": float(sorted(tb)[len(tb) // 2]),
                    "median_trials_after": float(sorted(ta)[len(ta) // 2]),
                    "p_after_needs_more_trials": p,
                    "as_good": sa >= sb and p >= LEVEL,
                }
            )
    print(f"before: {before['label']}; after: {after['label']}")
    print(
        "| experiment | learners | solved before / after | median trials before / after | identical | p (after worse) | as good |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['experiment']} | {r['learners']} | {r['solved_before']} / {r['solved_after']} | "
            f"{r['median_trials_before']:g} / {r['median_trials_after']:g} | {'yes' if r['identical_trials'] else 'no'} | "
            f"{r['p_after_needs_more_trials']:.3g} | {'yes' if r['as_good'] else 'no'} |"
        )
    if out is not None:
        summary = {
            "test": f"one-sided Mann-Whitney U (scipy.stats.mannwhitneyu, alternative='greater') at {LEVEL}",
            "before": before["label"],
            "after": after["label"],
            "rows": rows,
        }
        out.write_text(json.dumps(summary, indent=1) + "\n")
    if not all(r["as_good"] for r in rows):
        sys.exit(1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the experiments with the imported reachrl")
    r.add_argument("out", type=Path)
    r.add_argument("--label", default="this build")
    c = sub.add_parser("compare", help="compare two runs' learners")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    c.add_argument("--out", type=Path)
    args = ap.parse_args()
    if args.command == "run":
        run(args.out, args.label)
    else:
        compare(args.before, args.after, args.out)


if __name__ == "__main__":
    main()
