"""What another CPU changes: the pipeline run with NumPy's and SciPy's
OpenBLAS held to other kernels, as machines of another vendor would run it.

For each kernel (``OPENBLAS_CORETYPE``; the machine's own first) a child
process fits the paper's tasks and runs the golden learners twice: from its
own fit, and from the stored tables of ``tests/data/golden_tasks.npz``; it
also reruns the learners of the committed experiments that
``tests/test_bit_identity.py`` checks. The parent prints how far each
kernel's tables lie from the stored ones, whether the core gave the golden
bits from the stored tables (it must, whatever the kernel), and how the trial
counts of learners fitted on that kernel differ; with ``--out`` it writes the
figures as JSON (docs/results/reproducibility.json backs docs/design.md).

    python benches/cpu_kernels.py --out docs/results/reproducibility.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

# Kernels every x86_64 machine of the project's kind can run (AVX2 and
# older); "own" is whatever OpenBLAS picks for this CPU.
X86_KERNELS = ["own", "Haswell", "Sandybridge", "Prescott"]
ARM_KERNELS = ["own", "ARMV8"]


def blas_kernels() -> list[str]:
    """The OpenBLAS kernels in use, as threadpoolctl reports them."""
    import threadpoolctl

    return sorted({str(i.get("architecture")) for i in threadpoolctl.threadpool_info() if i["internal_api"] == "openblas"})


def child(out: Path) -> None:
    import golden
    from committed import committed_experiments

    fitted = golden.fitted_tasks()
    golden.save_tasks(fitted, out.with_suffix(".npz"))
    report = {
        "kernels": blas_kernels(),
        "golden_from_fit": golden.compute(fitted),
        "golden_from_stored": golden.compute(),
        "experiments": {name: [int(r.trials) for r in runs] for name, (runs, _) in committed_experiments().items()},
    }
    out.write_text(json.dumps(report))


def table_differences(path: Path) -> dict[str, float]:
    """Largest absolute and relative difference of every stored float."""
    import golden

    worst_abs = worst_rel = 0.0
    differ = total = 0
    with np.load(path) as new, np.load(golden.TASKS) as old:
        for key in old.files:
            a, b = old[key], new[key]
            if a.dtype.kind != "f":
                continue
            d = np.abs(a - b)
            differ += int(np.count_nonzero(d))
            total += a.size
            worst_abs = max(worst_abs, float(d.max(initial=0.0)))
            scale = np.maximum(np.abs(a), np.abs(b))
            rel = np.divide(d, scale, out=np.zeros_like(d), where=scale > 0)
            worst_rel = max(worst_rel, float(rel.max(initial=0.0)))
    return {"max_abs": worst_abs, "max_rel": worst_rel, "floats_differing": differ, "floats": total}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kernels", nargs="*", help="OPENBLAS_CORETYPE values ('own': the machine's choice)")
    ap.add_argument("--out", type=Path, help="write the figures as JSON")
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child)
        return
    import golden

    expected = json.loads(golden.GOLDEN.read_text())
    kernels = args.kernels or (X86_KERNELS if platform.machine() in ("x86_64", "AMD64") else ARM_KERNELS)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k in kernels:
            env = dict(os.environ)
            if k != "own":
                env["OPENBLAS_CORETYPE"] = k
            path = Path(tmp) / f"{k}.json"
            subprocess.run([sys.executable, __file__, "--child", str(path)], env=env, check=True)
            rep = json.loads(path.read_text())
            fit = rep["golden_from_fit"]
            rows[k] = {
                "openblas": rep["kernels"],
                "tables": table_differences(path.with_suffix(".npz")),
                "core_bit_identical_from_stored_tables": rep["golden_from_stored"] == expected,
                "golden_bit_identical_from_fit": sum(fit[n] == expected[n] for n in expected),
                "golden_same_trials_from_fit": sum(fit[n]["trials"] == expected[n]["trials"] for n in expected),
                "golden_trials_from_fit": {n: fit[n]["trials"] for n in expected},
                "experiment_trials": rep["experiments"],
            }
    own = rows[kernels[0]]["experiment_trials"]
    print(
        f"{'kernel':12s} {'openblas':14s} {'tables max abs':>14s} {'max rel':>9s} {'core ok':>8s} "
        f"{'golden bits/trials (fit)':>26s}"
    )
    for k, r in rows.items():
        t = r["tables"]
        print(
            f"{k:12s} {','.join(r['openblas']):14s} {t['max_abs']:14.3g} {t['max_rel']:9.3g} "
            f"{str(r['core_bit_identical_from_stored_tables']):>8s} "
            f"{r['golden_bit_identical_from_fit']:>12d}/{r['golden_same_trials_from_fit']} of {len(expected)}"
        )
        for name, trials in r["experiment_trials"].items():
            moved = sum(a != b for a, b in zip(trials, own[name], strict=True))
            print(f"{'':12s} {name}: {sum(trials)} trials in all, {moved} of {len(trials)} learners differ from {kernels[0]}")
    if args.out:
        doc = {"machine": f"{platform.machine()} {platform.processor() or ''}".strip(), "kernels": rows}
        args.out.write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
