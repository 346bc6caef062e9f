"""The ``reachrl`` command line: a quick demonstration, the paper's
experiments and report, a user's task file (check, learn), and the view of
any result.

The package's modules are imported inside the commands: ``--help`` and
argument errors answer without loading numpy, scikit-learn or matplotlib.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from .parser import build_parser

__all__ = ["build_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    for name in ("runs", "threads", "learners"):
        v = getattr(args, name, None)
        if v is not None and v < 1:
            parser.error(f"--{name} must be at least 1, got {v}")
    if (getattr(args, "seed", 0) or 0) < 0:
        parser.error(f"--seed must be non-negative, got {args.seed}")
    try:
        return int(args.func(args))
    except (FileNotFoundError, ImportError, OSError) as exc:  # missing files, Dask missing or unreachable
        print(f"reachrl: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # ConfigError included
        print(f"reachrl: error: {exc}", file=sys.stderr)
        return 2
