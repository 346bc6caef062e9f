"""Demonstrations from ROS bags: the ``sensor_msgs/JointState`` messages of
one topic, read with the ``rosbags`` package (pure Python; ROS 1 ``.bag``
files and ROS 2 bag folders, no ROS install).

One bag of several demonstrations is split at the pauses between them (the
arm at rest, or no messages, for ``pause`` seconds) or at given time
windows; several bags give one demonstration a bag. Time is each message's
header stamp, or the time the bag received it when the stamp is zero (a
driver that does not stamp).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._arrays import Float
from ..imitation.recording import RecordedDemo, Recording

#: The topic a ROS robot driver publishes its joint states on.
DEFAULT_TOPIC = "/joint_states"
#: Rest (or silence) this long, seconds, separates two demonstrations of one bag.
DEFAULT_PAUSE = 1.0
#: The message type read.
JOINT_STATE = ("sensor_msgs/msg/JointState", "sensor_msgs/JointState")


@dataclass(frozen=True)
class Stream:
    """The joint states of one topic of one bag, in the bag's order.

    Attributes
    ----------
    times : (n,) ndarray
        Seconds from the first message's time.
    positions : (n, s) ndarray
    joint_names : list of str
    messages : (n,) ndarray of int
        Each sample's message number on the topic, from 1.
    source : str
    skipped : int
        Messages without every joint read (e.g. a gripper's own).
    """

    times: Float
    positions: Float
    joint_names: list[str]
    messages: np.ndarray
    source: str
    skipped: int


def is_bag(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a ROS 1 bag (``.bag``) or a ROS 2 bag (a folder with metadata.yaml)."""
    p = Path(path)
    return (p.is_file() and p.suffix == ".bag") or (p.is_dir() and (p / "metadata.yaml").is_file())


def bags_in(path: str | os.PathLike[str]) -> list[Path]:
    """The bags ``path`` names: itself, or the bags in a folder of bags, by name."""
    p = Path(path)
    if is_bag(p):
        return [p]
    if p.is_dir():
        found = sorted(c for c in p.iterdir() if is_bag(c))
        if found:
            return found
        raise ValueError(f"{p}: neither a ROS 2 bag (no metadata.yaml) nor a folder of bags")
    if not p.exists():
        raise FileNotFoundError(f"no bag {str(p)!r}")
    raise ValueError(f"{p}: not a ROS bag (a ROS 1 bag is a .bag file, a ROS 2 bag a folder holding metadata.yaml)")


def _reader(bag: Path):  # type: ignore[no-untyped-def]
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # pragma: no cover - a dependency of the package
        raise ImportError("reading ROS bags needs the rosbags package: pip install rosbags") from None
    return AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE))


def read_stream(bag: str | os.PathLike[str], topic: str = DEFAULT_TOPIC, joint_names: Sequence[str] | None = None) -> Stream:
    """The joint states of ``topic`` in one bag.

    Parameters
    ----------
    bag : path
        A ROS 1 ``.bag`` file or a ROS 2 bag folder.
    topic : str
        A topic of ``sensor_msgs/JointState`` messages.
    joint_names : sequence of str, optional
        The joints to read, in this order (default: the first message's);
        messages that lack one are skipped, and counted.

    Raises
    ------
    ValueError
        For a bag that cannot be read, a topic it does not have or of another
        type, a message whose names and positions disagree, or no message with
        every joint, naming the bag, topic and message.
    """
    path = Path(bag)
    source = f"{path} {topic}"
    try:
        reader = _reader(path)
        reader.open()
    except ImportError:
        raise
    except Exception as exc:  # rosbags raises its own errors for damaged bags
        raise ValueError(f"{path}: cannot read the bag: {exc}") from None
    try:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:
            topics = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})
            raise ValueError(f"{path}: no topic {topic!r}; the bag has {topics}")
        wrong = [c.msgtype for c in connections if c.msgtype not in JOINT_STATE]
        if wrong:
            raise ValueError(f"{path}: {topic} carries {wrong[0]}, not sensor_msgs/JointState")
        names = None if joint_names is None else list(joint_names)
        stamps: list[int] = []
        rows: list[Float] = []
        numbers: list[int] = []
        skipped = 0
        for k, (con, received, raw) in enumerate(reader.messages(connections=connections), start=1):
            try:
                msg = reader.deserialize(raw, con.msgtype)
            except Exception as exc:
                raise ValueError(f"{source}: message {k} cannot be decoded: {exc}") from None
            msg_names = list(msg.name)
            position = np.asarray(msg.position, dtype=float)
            if len(position) != len(msg_names):
                raise ValueError(f"{source}: message {k} names {len(msg_names)} joints but has {len(position)} positions")
            if names is None:
                names = msg_names
            index = {n: i for i, n in enumerate(msg_names)}
            if any(n not in index for n in names):
                skipped += 1
                continue
            stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
            stamps.append(stamp if stamp > 0 else int(received))
            rows.append(position[[index[n] for n in names]])
            numbers.append(k)
    finally:
        reader.close()
    if not rows:
        raise ValueError(
            f"{source}: no JointState message has every joint of {names}" + (f" ({skipped} read)" if skipped else "")
        )
    assert names is not None
    t_ns = np.asarray(stamps, dtype=np.int64)
    times = (t_ns - t_ns[0]).astype(float) * 1e-9
    return Stream(times, np.array(rows), names, np.asarray(numbers), source, skipped)


def split(stream: Stream, pause: float, rest_speed: float, dt: float) -> list[tuple[int, int]]:
    """Sample ranges ``[first, last]`` of the demonstrations in a stream: the
    stretches of motion between pauses, a pause being ``pause`` seconds or
    more of silence or of the arm at rest (its fastest joint slower than
    ``rest_speed`` on a grid of step ``dt``), with one sample of rest kept
    at each end."""
    t, q = stream.times, stream.positions
    cuts = [0, *(np.flatnonzero(np.diff(t) >= pause) + 1).tolist(), len(t)]
    spans: list[tuple[int, int]] = []
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if b - a < 2:
            continue
        ta = t[a:b]
        grid = ta[0] + dt * np.arange(int(np.floor((ta[-1] - ta[0]) / dt + 1e-9)) + 1)
        if len(grid) < 2:
            continue
        g = np.column_stack([np.interp(grid, ta, q[a:b, j]) for j in range(q.shape[1])])
        moving = np.flatnonzero(np.abs(np.gradient(g, dt, axis=0)).max(axis=1) > rest_speed)
        if len(moving) == 0:
            continue
        # rest between two moving samples lasts (gap - 1) steps
        breaks = np.flatnonzero((np.diff(moving) - 1) * dt >= pause)
        for first, last in zip(np.r_[moving[0], moving[breaks + 1]], np.r_[moving[breaks], moving[-1]], strict=True):
            lo, hi = grid[max(first - 1, 0)], grid[min(last + 1, len(grid) - 1)]
            # the raw samples around that span of the grid
            i0 = max(int(np.searchsorted(ta, lo, side="right")) - 1, 0)
            i1 = min(int(np.searchsorted(ta, hi, side="left")), len(ta) - 1)
            spans.append((a + i0, a + i1))
    return spans


def read_bags(
    paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    topic: str = DEFAULT_TOPIC,
    joint_names: Sequence[str] | None = None,
    pause: float = DEFAULT_PAUSE,
    windows: Sequence[Sequence[float]] | None = None,
    rest_speed: float = 0.02,
    dt: float = 0.02,
) -> Recording:
    """Demonstrations from ROS bags, as a :class:`Recording` to resample.

    Parameters
    ----------
    paths : path or sequence of paths
        A bag, a folder of bags, or a list of bags. Several bags give one
        demonstration each; one bag is split into demonstrations at its pauses.
    topic : str
        The ``sensor_msgs/JointState`` topic.
    joint_names : sequence of str, optional
        The joints to read (default: the first message's).
    pause : float
        Seconds of rest or silence that separate two demonstrations of one bag.
    windows : sequence of (start, end), optional
        Instead of pauses, the demonstrations' time windows in one bag,
        seconds from its first message.
    rest_speed, dt : float
        What counts as rest, on a grid of which step (as in
        :class:`~reachrl.imitation.recording.ResampleOptions`).

    Returns
    -------
    Recording
        Rows are message numbers on the topic.
    """
    items = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
    bags = [b for p in items for b in bags_in(p)]
    if not bags:
        raise ValueError("no bags given")
    if not (np.isfinite(pause) and pause > 0):
        raise ValueError(f"pause must be a positive number of seconds, got {pause!r}")
    if windows is not None and len(bags) > 1:
        raise ValueError("windows split one bag; with several bags each is one demonstration")
    demos: list[RecordedDemo] = []
    names = None if joint_names is None else list(joint_names)
    for bag in bags:
        stream = read_stream(bag, topic, names)
        names = stream.joint_names
        if len(bags) > 1:
            spans = [(0, len(stream.times) - 1)]
            labels = [bag.name]
        elif windows is not None:
            spans = _windows(stream, windows)
            labels = [f"{bag.name} window {i + 1}" for i in range(len(spans))]
        else:
            spans = split(stream, pause, rest_speed, dt)
            labels = [f"{bag.name} demonstration {i + 1}" for i in range(len(spans))]
        if not spans:
            raise ValueError(f"{stream.source}: the arm never moves faster than rest_speed = {rest_speed} rad/s")
        for (a, b), label in zip(spans, labels, strict=True):
            demos.append(RecordedDemo(stream.times[a : b + 1], stream.positions[a : b + 1], stream.messages[a : b + 1], label))
    assert names is not None
    source = str(bags[0]) if len(bags) == 1 else f"{len(bags)} bags in {bags[0].parent}"
    return Recording(demos, names, f"{source} {topic}", "message")


def _windows(stream: Stream, windows: Sequence[Sequence[float]]) -> list[tuple[int, int]]:
    spans = []
    for i, w in enumerate(windows):
        if len(w) != 2 or not (np.isfinite(w[0]) and np.isfinite(w[1]) and w[0] < w[1]):
            raise ValueError(f"window {i + 1}: expected [start, end] seconds with start < end, got {list(w)}")
        idx = np.flatnonzero((stream.times >= w[0]) & (stream.times <= w[1]))
        if len(idx) == 0:
            raise ValueError(
                f"{stream.source}: window {i + 1} [{w[0]}, {w[1]}] s holds no message (the bag spans "
                f"0 to {stream.times[-1]:.3f} s)"
            )
        spans.append((int(idx[0]), int(idx[-1])))
    return spans
