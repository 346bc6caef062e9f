"""The reproducibility contract of docs/design.md holds under another CPU's
rounding: the suite's machine-sensitive tests run again in a process whose
OpenBLAS (NumPy's and SciPy's) is held to another kernel, as a machine of
the other vendor would run them."""

import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest
import threadpoolctl

TESTS = Path(__file__).parent
# The generic kernels of each architecture that every machine of the kind
# can run; the first that differs from this machine's choice is used.
GENERIC = {"x86_64": ["Prescott", "Sandybridge"], "aarch64": ["ARMV8", "NEOVERSEN1"]}

CHILD = """
import sys, threadpoolctl, pytest
import numpy, scipy.linalg, sklearn.mixture  # load every OpenBLAS first
kernels = {i.get("architecture") for i in threadpoolctl.threadpool_info() if i["internal_api"] == "openblas"}
if not kernels or kernels & set(sys.argv[1].split(",")):
    sys.exit(f"OpenBLAS did not switch kernel: {sorted(map(str, kernels))}")
sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *sys.argv[2:]]))
"""


def _own_kernels() -> set[str]:
    import scipy.linalg  # noqa: F401  (threadpoolctl sees only loaded libraries)

    return {str(i.get("architecture")) for i in threadpoolctl.threadpool_info() if i["internal_api"] == "openblas"}


def test_the_contract_holds_with_another_blas_kernel():
    own = _own_kernels()
    choices = [k for k in GENERIC.get(platform.machine(), []) if k not in own]
    if not own or not choices:
        pytest.skip(f"no other OpenBLAS kernel known for {platform.machine()} (this machine uses {sorted(own)})")
    env = dict(os.environ, OPENBLAS_CORETYPE=choices[0])
    tests = [
        str(TESTS / "test_bit_identity.py"),
        str(TESTS / "test_task_file.py") + "::test_the_example_files_are_what_their_script_writes",
    ]
    done = subprocess.run(
        [sys.executable, "-c", CHILD, ",".join(own), *tests], env=env, cwd=TESTS, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, f"under OPENBLAS_CORETYPE={choices[0]}:\n{done.stdout[-4000:]}\n{done.stderr[-2000:]}"
