"""The tables of ``docs/results.md``, made from the experiments' summary files.

``reachrl experiment all --out results/all`` writes one ``summary.json`` per
experiment; the small summaries are kept in the repository under
``docs/results/<experiment>/summary.json``, and every number in the result
tables is computed here from them. ``docs/results.md`` marks each generated
table with ``<!-- report:NAME -->`` ... ``<!-- /report:NAME -->``;
:func:`render` replaces what stands between the marks, so the prose around
the tables is written by hand and the numbers never are.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .._io import read_json
from .catalogue import EXPERIMENT_TASKS

#: The experiments whose summaries the report reads, in report order.
EXPERIMENTS = tuple(EXPERIMENT_TASKS)

#: The paper's figures of merit (section 3), quoted for comparison.
PAPER = {
    "fig7_distance": "~330 trials",
    "fig7_convergence": "~1370 trials, reward settles near -300",
    "fig7_rl": "needs more trials than ds+rl",
    "fig8": "most positions below 300 trials; the lowest positions and the far side hardest",
    "fig9": "mean 3495 trials; lower starts harder; failures at every start",
    "fig15": "mean 1253 trials; trials rise up to start 16, start 17 on solved at trial 1",
    "fig13": "starts 10-14 at trial 1; the left-most starts fail more; right starts solved in few trials, mostly from above",
    "trial_time": "~0.13 s (300 trials ~40 s, Matlab, 2.4 GHz Pentium 4)",
    "rl_learner": "7 min 46 s (mean over the starts)",
    "ds_learner": "2 min 47 s (mean over the starts)",
}

Summaries = Mapping[str, Mapping[str, Any]]


def load_summaries(root: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """Every experiment's ``summary.json`` under ``root/<experiment>/``.

    Returns
    -------
    dict of experiment name to summary
    """
    out = {}
    for name in EXPERIMENTS:
        path = Path(root) / name / "summary.json"
        if not path.is_file():
            raise FileNotFoundError(f"no summary {path}: run `reachrl experiment all --out {root}` first")
        out[name] = read_json(path)
    return out


def copy_summaries(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> list[Path]:
    """Copy the experiments' ``summary.json`` files from ``source`` (an
    ``experiment all`` output) to ``target``, keeping the layout.

    Returns
    -------
    list of Path
        The files written.
    """
    load_summaries(source)  # refuse an incomplete source before copying anything
    written = []
    for name in [*EXPERIMENTS, ""]:
        src = Path(source) / name / "summary.json"
        if src.is_file():
            dst = Path(target) / name / "summary.json"
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
            written.append(dst)
    return written


def _n(x: float | None, digits: int = 0) -> str:
    return "-" if x is None else f"{x:,.{digits}f}".replace(",", " ")


def _solved(st: Mapping[str, Any]) -> str:
    return f"{st['solved']}/{st['runs']}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _per_trial_us(st: Mapping[str, Any]) -> float:
    return 1e6 * st["total_wall_time_s"] / st["total_trials"]


def overview(s: Summaries) -> str:
    """The paper's figures of merit beside ours."""
    f7, f8, f9, f15, f13 = (s[k] for k in ("fig7", "fig8", "fig9", "fig15", "fig13"))
    d, c, rl = f7["distance_stop"], f7["convergence_stop"], f7["rl_alone"]
    rows = [
        [
            "Box task, ds+rl, distance stop (Fig 7a), 12 runs",
            PAPER["fig7_distance"],
            f"{_solved(d)} solved, median {_n(d['median_trials'], 1)}, mean {_n(d['mean_trials'], 1)} trials",
        ],
        [
            "Box task, ds+rl, convergence stop (Fig 7b), 12 runs",
            PAPER["fig7_convergence"],
            f"stops after median {_n(c['median_trials'])} trials; noise-free reward of the means at the stop, "
            f"mean {_n(f7['convergence_final_evaluation_mean'])}; final DS path within the success distance: "
            f"{f7['convergence_ds_within_d']}/{c['runs']}",
        ],
        [
            "Box task, RL alone, default start, 12 runs",
            PAPER["fig7_rl"],
            f"{_solved(rl)} solved, median {_n(rl['median_trials'])}, mean {_n(rl['mean_trials'])} trials",
        ],
        [
            f"Fig 8: the plate over a {int(len(f8['mean_trials']) ** 0.5)}-square grid",
            PAPER["fig8"],
            f"{f8['valid_positions']} of {f8['positions']} positions usable, {f8['positions_mostly_solved']} mostly solved; "
            f"mean trials {_n(min(m for m in f8['mean_trials'] if m is not None))} to "
            f"{_n(max(m for m in f8['mean_trials'] if m is not None))}",
        ],
        [
            "Figs 9-11: RL alone over the starts",
            PAPER["fig9"],
            f"{_solved(f9['overall'])} solved, mean {_n(f9['overall']['mean_trials'])} trials",
        ],
        [
            "Fig 15: ds+rl over the same starts",
            PAPER["fig15"],
            f"{_solved(f15['overall'])} solved, mean {_n(f15['overall']['mean_trials'])} trials; "
            f"{f15['overall']['first_trial']} learners at trial 1",
        ],
        [
            "Figs 12-14: the chess task over the starts",
            PAPER["fig13"],
            f"{_solved(f13['overall'])} solved ({100 * f13['success_rate']:.1f} %), {f13['overall']['first_trial']} at trial 1",
        ],
    ]
    return _table(["experiment", "paper", "reachrl"], rows)


def timing(s: Summaries) -> str:
    """Time per trial and per learner, both as sweep means like the paper's."""
    f9, f15 = s["fig9"]["overall"], s["fig15"]["overall"]
    rows = [
        ["one trial (RL alone sweep, Fig 9)", PAPER["trial_time"], f"{_n(_per_trial_us(f9))} µs"],
        ["one learner, RL alone (mean over the Fig 9 sweep)", PAPER["rl_learner"], f"{_n(f9['mean_wall_time_s'], 3)} s"],
        ["one learner, ds+rl (mean over the Fig 15 sweep)", PAPER["ds_learner"], f"{_n(f15['mean_wall_time_s'], 3)} s"],
    ]
    return _table(["", "paper", "reachrl (one thread a learner)"], rows)


def wall_times(s: Summaries) -> str:
    """Wall time of each experiment."""
    rows = [[name, f"{_n(s[name]['wall_time_s'], 1)} s"] for name in EXPERIMENTS]
    rows.append(["all", f"{_n(sum(s[name]['wall_time_s'] for name in EXPERIMENTS), 1)} s"])
    return _table(["experiment", "wall time"], rows)


def fig7(s: Summaries) -> str:
    """The box task's three learner groups."""
    f7 = s["fig7"]
    rows = []
    for key, label in (
        ("distance_stop", "ds+rl, distance stop"),
        ("convergence_stop", "ds+rl, convergence stop"),
        ("rl_alone", "RL alone"),
    ):
        st = f7[key]
        rows.append([label, _solved(st), _n(st["median_trials"], 1), _n(st["mean_trials"], 1), f"{st['touching']}/{st['runs']}"])
    return _table(["learners (12 each)", "solved", "median trials", "mean trials", "final DS path touches an obstacle"], rows)


def plate(s: Summaries) -> str:
    """Where the box task's plate stands."""
    p = s["fig7"]["plate"]
    centre = ", ".join(f"{c:.3f}" for c in p["center"])
    return _table(["plate centre [m]", "yaw"], [[f"({centre})", f"{p['yaw_deg']:.1f}°"]])


def variants(s: Summaries) -> str:
    """Each of the paper's literal rules alone."""
    rows = [
        [name, _solved(st), _n(st["median_trials"], 1), _n(st["mean_trials"])] for name, st in s["variants"]["variants"].items()
    ]
    return _table(["variant", "solved", "median trials", "mean trials"], rows)


def _sweep(st: Mapping[str, Any], extra: Callable[[int, Mapping[str, Any]], list[str]], extra_header: list[str]) -> str:
    rows = []
    for i, p in enumerate(st["per_start"]):
        rows.append([str(i + 1), _solved(p), _n(p["median_trials"]), _n(p["mean_trials"]), *extra(i, p)])
    return _table(["start", "solved", "median trials", "mean trials", *extra_header], rows)


def fig9(s: Summaries) -> str:
    """RL alone from every start."""
    f9 = s["fig9"]
    return _sweep(f9, lambda i, p: [f"{f9['starts'][i][2]:.3f}"], ["start z [m]"])


def fig15(s: Summaries) -> str:
    """ds+rl from every start."""
    f15 = s["fig15"]
    clears = f15["unlearned_path_clears_plate"]
    return _sweep(
        f15, lambda i, p: [f"{p['first_trial']}", "yes" if clears[i] else "no"], ["at trial 1", "unlearned path clears the plate"]
    )


def fig13(s: Summaries) -> str:
    """The chess task from every start."""
    f13 = s["fig13"]
    return _sweep(
        f13,
        lambda i, p: [f"{f13['starts'][i][1]:.3f}", f"{p['first_trial']}", f"{p['from_above']}"],
        ["start y [m]", "at trial 1", "solved from above"],
    )


def fig8(s: Summaries) -> str:
    """Mean trials at every plate position of the grid."""
    f8 = s["fig8"]
    grid = int(round(len(f8["mean_trials"]) ** 0.5))
    step = 100 * f8["settings"]["experiment"]["grid_step"]
    offsets = [step * (i - (grid - 1) / 2) for i in range(grid)]
    rows = []
    for r in reversed(range(grid)):  # highest row first, as on the heat map
        cells = f8["mean_trials"][r * grid : (r + 1) * grid]
        rows.append([f"{offsets[r]:+.0f} cm up"] + ["-" if m is None else _n(m) for m in cells])
    return _table(["", *[f"{o:+.0f} cm across" for o in offsets]], rows)


def clearance(s: Summaries) -> str:
    """The box task under success rules that forbid sliding along the plate."""
    rows = [
        [name, _solved(st), _n(st["median_trials"], 1), f"{st['touching']}/{st['runs']}", f"{st['median_clearance_mm']:.1f} mm"]
        for name, st in s["clearance"]["rules"].items()
    ]
    return _table(["success rule", "solved", "median trials", "final DS path touches", "median clearance"], rows)


def convergence(s: Summaries) -> str:
    """The convergence stop with each weight of the dynamical-system term."""
    rows = [
        [
            w + (" (the paper's reward)" if float(w) == 0 else ""),
            f"{st['ds_within_d']}/{st['runs']}",
            _n(st["median_trials"]),
            f"{st['modulation_within_d']}/{st['runs']}",
            f"{st['median_ds_distance']:.3f} rad",
        ]
        for w, st in s["convergence"]["weights"].items()
    ]
    header = [
        "DS term weight w",
        "DS path within the success distance at the stop",
        "median trials at the stop",
        "modulation within it",
        "median DS distance",
    ]
    return _table(header, rows)


def optimisers(s: Summaries) -> str:
    """Each policy-search method on the same tasks and budget."""
    table = s["optimisers"]["groups"]
    methods = list(next(iter(table.values())))
    rows = []
    for label, per in table.items():
        rows.append(
            [label] + [f"{_solved(per[m])}, {_n(per[m]['median_trials'])} / {_n(per[m]['mean_trials'])}" for m in methods]
        )
    rows.append(
        ["mean wall time a learner, box ds+rl"] + [f"{1000 * table['box ds+rl'][m]['mean_wall_time_s']:.0f} ms" for m in methods]
    )
    return _table(["task (runs)", *[f"{m}: solved, median / mean trials" for m in methods]], rows)


def optimiser_tuning(s: Summaries) -> str:
    """The grid each black-box method's main setting was chosen from."""
    rows = []
    for method, t in s["optimisers"]["tuning"].items():
        tried = "; ".join(f"{v}: {st['solved']}/{st['runs']}, mean {_n(st['mean_trials'])}" for v, st in t["values"].items())
        rows.append([method, t["setting"], tried, str(t["chosen"])])
    return _table(["method", "setting", "tried (solved, mean trials; box task, ds+rl and rl, other seeds)", "chosen"], rows)


def late_obstacle_screen(s: Summaries) -> str:
    """The late-obstacle census and screen, per band of first contact."""
    lo = s["late-obstacle"]
    sc = lo["screen"]
    rows = [
        [
            f"{100 * b['from']:.0f}-{100 * b['to']:.0f} %",
            str(b["candidates"]),
            f"{b['all_solved']}",
            f"{b['none_solved']}",
            _n(b["median_trials"], 1),
            _n(b["max_median_trials"], 1),
        ]
        for b in sc["bands"]
    ]
    header = [
        "first contact",
        "late obstacles",
        f"all {sc['runs']} solved",
        "none solved",
        "median of median trials",
        "largest median trials",
    ]
    return _table(header, rows)


def late_obstacle(s: Summaries) -> str:
    """The chosen late obstacles: fixed and learned gamma, RL alone."""
    groups = s["late-obstacle"]["groups"]
    modes = list(next(iter(groups.values())))
    rows = []
    for label, per in groups.items():
        cells = []
        for m in modes:
            st = per[m]
            p = f", p {st['median_gamma_power']:.2f}" if "learned" in m else ""
            cells.append(f"{_solved(st)}, {_n(st['median_trials'])} / {_n(st['mean_trials'])}{p}")
        rows.append([label, *cells])
    return _table(["obstacle", *[f"{m}: solved, median / mean trials" for m in modes]], rows)


#: Every generated table, by the name its markers use.
TABLES: dict[str, Callable[[Summaries], str]] = {
    "overview": overview,
    "timing": timing,
    "wall-times": wall_times,
    "fig7": fig7,
    "plate": plate,
    "variants": variants,
    "fig8": fig8,
    "fig9": fig9,
    "fig15": fig15,
    "fig13": fig13,
    "clearance": clearance,
    "convergence": convergence,
    "optimisers": optimisers,
    "optimiser-tuning": optimiser_tuning,
    "late-obstacle-screen": late_obstacle_screen,
    "late-obstacle": late_obstacle,
}

_MARK = re.compile(r"(<!-- report:(?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- /report:(?P=name) -->)", re.S)


def render(markdown: str, summaries: Summaries) -> str:
    """``markdown`` with every marked table regenerated from ``summaries``.

    Returns
    -------
    str
    """
    unknown = sorted({m.group("name") for m in _MARK.finditer(markdown)} - set(TABLES))
    if unknown:
        raise ValueError(f"unknown report table(s) {unknown}; known: {sorted(TABLES)}")
    return _MARK.sub(lambda m: m.group(1) + TABLES[m.group("name")](summaries) + "\n" + m.group(4), markdown)
