"""The core's arithmetic is the same on any machine: it imports no
transcendental function from the platform's libm, whose code glibc chooses
by CPU features at run time (docs/design.md, "The same bits on any
machine"), but the three that libraries call on paths the design names."""

from __future__ import annotations

import pytest

from reachrl import _core

elftools = pytest.importorskip("elftools.elf.elffile", reason="pyelftools reads the extension's ELF symbols")

# C99 <math.h> functions whose results the platform rounds its own way
# (sqrt, fma, floor and the like are exactly rounded everywhere).
_ROUNDED = {
    "sin", "cos", "tan", "sincos", "asin", "acos", "atan", "atan2",
    "sinh", "cosh", "tanh", "asinh", "acosh", "atanh",
    "exp", "exp2", "exp10", "expm1", "log", "log2", "log10", "log1p",
    "pow", "cbrt", "hypot", "erf", "erfc", "lgamma", "tgamma",
}  # fmt: skip
_ROUNDED |= {f + "f" for f in _ROUNDED}

# What libraries call where the core's paths do not go (docs/design.md).
_LIBRARIES = {
    "atan2": "urdf-rs: a URDF 1.1 quat_xyzw origin to roll-pitch-yaw",
    "asin": "urdf-rs: a URDF 1.1 quat_xyzw origin to roll-pitch-yaw",
    "sincosf": "mesh-loader: a COLLADA <rotate> node",
    "sincos": "parry: a scaled ball or cylinder triangulated",
}


def imported_functions(path: str) -> set[str]:
    """The undefined (imported) function names of a shared object's
    dynamic symbol table, without their version suffix."""
    with open(path, "rb") as f:
        elf = elftools.ELFFile(f)
        table = elf.get_section_by_name(".dynsym")
        return {s.name.split("@")[0] for s in table.iter_symbols() if s.entry.st_shndx == "SHN_UNDEF" and s.name}


def test_the_core_takes_no_rounded_function_from_the_platform():
    if not _core.__file__.endswith(".so"):
        pytest.skip("the extension is not an ELF shared object on this platform")
    imported = imported_functions(_core.__file__)
    assert "malloc" in imported  # the table read is the right one
    assert imported & _ROUNDED <= set(_LIBRARIES), sorted(imported & _ROUNDED - set(_LIBRARIES))
