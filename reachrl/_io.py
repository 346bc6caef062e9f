"""Writing results so that nothing is lost: every file is written to a
temporary sibling and moved into place with ``os.replace``, which is atomic on
POSIX and Windows, so an interrupted run never leaves a half-written file."""

from __future__ import annotations

import json
import math
import os
import stat
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_CREATE_MODE = _umask_mode()


def read_bounded(path: str | os.PathLike[str], what: str, limit: int) -> bytes:
    """The bytes of the regular file ``path`` (a ``what``), refusing devices,
    folders and files over ``limit`` bytes before reading.

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    ValueError
        For anything that is not a regular file of at most ``limit`` bytes.
    """
    p = Path(path)
    try:
        info = p.stat()
    except OSError as exc:
        raise FileNotFoundError(f"cannot read {what} {os.fspath(path)!r}: {exc.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ValueError(f"{what} {os.fspath(path)!r} is not a regular file")
    if info.st_size > limit:
        raise ValueError(f"{what} {os.fspath(path)!r} has {info.st_size} bytes; at most {limit} are read")
    return p.read_bytes()


def read_npz(path: str | os.PathLike[str], what: str) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` file (never pickled objects), or a
    ValueError naming the file when it is not a whole ``.npz``."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"no {what} {os.fspath(path)!r}")
    try:
        if not zipfile.is_zipfile(p):
            raise ValueError("not an .npz (zip) file")
        with np.load(p, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{os.fspath(path)}: not a readable {what} ({exc})") from None


def _atomic_write(path: Path, write: Callable[[BinaryIO], object]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _CREATE_MODE)  # mkstemp makes 0600; give what open() would under the umask
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_json(path: str | os.PathLike[str], data: Any, strict: bool = False) -> Path:
    """Write ``data`` as indented JSON, atomically. ``strict`` writes
    infinite and NaN floats (a clearance with no obstacle, say) as ``null``,
    so that any tool reads the file; otherwise they are Python's
    ``Infinity`` and ``NaN``, which :func:`read_json` reads back as they were
    (settings markers must compare equal when read)."""
    text = json.dumps(_finite(data) if strict else data, indent=2, default=_jsonable, allow_nan=not strict) + "\n"
    return _atomic_write(Path(path), lambda fh: fh.write(text.encode()))


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8), atomically."""
    return _atomic_write(Path(path), lambda fh: fh.write(text.encode()))


def write_npz(path: str | os.PathLike[str], **arrays: Any) -> Path:
    """Write arrays to a compressed ``.npz``, atomically."""
    return _atomic_write(Path(path), lambda fh: np.savez_compressed(fh, **arrays))


def write_npz_uncompressed(path: str | os.PathLike[str], **arrays: Any) -> Path:
    """Write arrays to an uncompressed ``.npz``, atomically: for arrays of
    floats, which barely compress, written where time counts."""
    return _atomic_write(Path(path), lambda fh: np.savez(fh, **arrays))


def read_json(path: str | os.PathLike[str]) -> Any:
    """Read a JSON file written by :func:`write_json`."""
    return json.loads(Path(path).read_text())


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return _finite(value.tolist())
    if isinstance(value, np.floating):
        return _finite(float(value))
    return value


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} as JSON")
