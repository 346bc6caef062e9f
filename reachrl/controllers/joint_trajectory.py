"""A learned movement as robot controllers take it: a
``trajectory_msgs/JointTrajectory`` message, one point a sample with
positions, velocities, accelerations and ``time_from_start``, written as
YAML (what ``ros2 topic pub`` and controllers' tooling read), as a message
in a ROS 2 (or ROS 1) bag written with ``rosbags``, or as a CSV.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._arrays import Float
from .._io import read_bounded, write_text

#: The message type written.
MSGTYPE = "trajectory_msgs/msg/JointTrajectory"
#: The topic of the exported bag unless one is given (ros2_control's
#: joint_trajectory_controller listens on <controller>/joint_trajectory).
DEFAULT_TOPIC = "/joint_trajectory_controller/joint_trajectory"
FORMATS = ("csv", "yaml", "bag")


@dataclass(frozen=True)
class JointTrajectory:
    """A timed joint trajectory.

    Attributes
    ----------
    joint_names : list of str
    times : (N,) ndarray
        Time from the start of each point, seconds.
    positions, velocities, accelerations : (N, s) ndarray
    """

    joint_names: list[str]
    times: Float
    positions: Float
    velocities: Float
    accelerations: Float

    @classmethod
    def from_samples(
        cls, joint_names: Sequence[str], times: ArrayLike, positions: ArrayLike, velocities: ArrayLike
    ) -> JointTrajectory:
        """A trajectory whose accelerations are its velocities' differences
        (``numpy.gradient`` in time: second order inside, first order at the ends)."""
        t = np.asarray(times, dtype=float)
        q = np.asarray(positions, dtype=float)
        v = np.asarray(velocities, dtype=float)
        if q.ndim != 2 or q.shape != v.shape or len(t) != len(q) or q.shape[1] != len(joint_names):
            raise ValueError(
                f"a trajectory needs times (N,) and positions and velocities (N, {len(joint_names)}); got {t.shape}, "
                f"{q.shape}, {v.shape}"
            )
        if len(t) < 2 or not np.all(np.diff(t) > 0):
            raise ValueError("a trajectory needs at least 2 points at increasing times")
        for name, a in (("times", t), ("positions", q), ("velocities", v)):
            bad = np.argwhere(~np.isfinite(a))
            if len(bad):
                raise ValueError(f"the trajectory's {name} are not finite at row {int(bad[0][0])}: nothing is exported")
        a = np.gradient(v, t, axis=0)
        return cls(list(joint_names), t, q, v, a)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> JointTrajectory:
        """Read ``trajectory.csv`` as ``reachrl learn`` writes it (or a
        results folder holding one): columns ``t``, each joint's position,
        then each joint's ``<name>_velocity``."""
        p = Path(path)
        if p.is_dir():
            p = p / "trajectory.csv"
        if not p.is_file():
            raise FileNotFoundError(f"no trajectory {str(p)!r} (give a reachrl learn results folder or its trajectory.csv)")
        text = read_bounded(p, "trajectory file", 256 << 20).decode("utf-8", errors="replace")
        rows = list(csv.reader(io.StringIO(text)))
        header = rows[0] if rows else []
        names = [h for h in header[1:] if not h.endswith("_velocity") and not h.endswith("_acceleration")]
        if not header or header[0] != "t" or [f"{n}_velocity" for n in names] != header[1 + len(names) : 1 + 2 * len(names)]:
            raise ValueError(f"{p}: expected the columns t, <joint>..., <joint>_velocity... of reachrl learn's trajectory.csv")
        try:
            data = np.array([[float(x) for x in r] for r in rows[1:]])
        except ValueError as exc:
            raise ValueError(f"{p}: {exc}") from None
        if data.ndim != 2 or data.shape[1] < 1 + 2 * len(names):
            raise ValueError(f"{p}: every row needs {1 + 2 * len(names)} values")
        s = len(names)
        return cls.from_samples(names, data[:, 0], data[:, 1 : 1 + s], data[:, 1 + s : 1 + 2 * s])

    # -- the message -----------------------------------------------------------
    def message(self, frame_id: str = "") -> dict[str, Any]:
        """The ``trajectory_msgs/JointTrajectory`` message as nested
        dictionaries, its fields named as in the message definition. The
        header stamp is zero: the controller starts the trajectory on receipt."""
        points = []
        for t, q, v, a in zip(self.times, self.positions, self.velocities, self.accelerations, strict=True):
            sec, nanosec = _duration(float(t))
            points.append(
                {
                    "positions": [float(x) for x in q],
                    "velocities": [float(x) for x in v],
                    "accelerations": [float(x) for x in a],
                    "effort": [],
                    "time_from_start": {"sec": sec, "nanosec": nanosec},
                }
            )
        return {
            "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id},
            "joint_names": list(self.joint_names),
            "points": points,
        }

    # -- files -----------------------------------------------------------------
    def to_yaml(self, path: str | os.PathLike[str]) -> Path:
        """Write the message as YAML (lists of numbers on one line each), atomically."""
        from ruamel.yaml import YAML

        yaml = YAML()  # keeps the fields in the message definition's order
        yaml.default_flow_style = None  # block mappings, flow lists of numbers
        yaml.width = 4096
        buf = io.StringIO()
        yaml.dump(self.message(), buf)
        return write_text(path, buf.getvalue())

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write columns ``t``, positions, ``<name>_velocity``, ``<name>_acceleration``, atomically."""
        n = self.joint_names
        header = ",".join(["t", *n, *(f"{j}_velocity" for j in n), *(f"{j}_acceleration" for j in n)])
        table = np.column_stack([self.times, self.positions, self.velocities, self.accelerations])
        return write_text(path, "\n".join([header, *(",".join(repr(float(x)) for x in row) for row in table)]) + "\n")

    def to_bag(self, path: str | os.PathLike[str], topic: str = DEFAULT_TOPIC) -> Path:
        """Write the message into a new bag: a ROS 1 bag for a ``.bag`` name,
        else a ROS 2 bag folder (SQLite storage). The bag is built beside
        ``path`` and moved into place, so a failure leaves nothing behind; an
        existing ``path`` is refused, never replaced."""
        from rosbags.typesys import Stores, get_typestore

        out = Path(path)
        if out.exists():
            raise FileExistsError(f"{out} exists; a bag is never written over")
        out.parent.mkdir(parents=True, exist_ok=True)
        ros1 = out.suffix == ".bag"
        store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        msg = _build(store, self.message())
        with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as tmp:
            staged = Path(tmp) / out.name
            if ros1:
                from rosbags.rosbag1 import Writer as Writer1

                with Writer1(staged) as w1:
                    con = w1.add_connection(topic, MSGTYPE, typestore=store)
                    w1.write(con, 0, store.serialize_ros1(msg, MSGTYPE))
            else:
                from rosbags.rosbag2 import Writer as Writer2

                with Writer2(staged, version=8) as w2:
                    con = w2.add_connection(topic, MSGTYPE, typestore=store)
                    w2.write(con, 0, store.serialize_cdr(msg, MSGTYPE))
            if out.exists():
                raise FileExistsError(f"{out} exists; a bag is never written over")
            shutil.move(str(staged), str(out))
        return out

    def save(self, path: str | os.PathLike[str], format: str, topic: str = DEFAULT_TOPIC) -> Path:
        """Write in one of :data:`FORMATS`."""
        if format == "csv":
            return self.to_csv(path)
        if format == "yaml":
            return self.to_yaml(path)
        if format == "bag":
            return self.to_bag(path, topic)
        raise ValueError(f"unknown format {format!r}; expected one of {list(FORMATS)}")


def _duration(t: float) -> tuple[int, int]:
    """Seconds as a ROS duration ``(sec, nanosec)``, ``0 <= nanosec < 1e9``."""
    ns = int(round(t * 1e9))
    return ns // 1_000_000_000, ns % 1_000_000_000


def _build(store: Any, message: dict[str, Any]) -> Any:
    """The rosbags message object of a :meth:`JointTrajectory.message`
    dictionary, with the types of ``store`` (a ROS 1 header has a ``seq``)."""
    t = store.types
    header_fields = {
        "stamp": t["builtin_interfaces/msg/Time"](**message["header"]["stamp"]),
        "frame_id": message["header"]["frame_id"],
    }
    if "seq" in t["std_msgs/msg/Header"].__dataclass_fields__:
        header_fields["seq"] = 0
    point = t["trajectory_msgs/msg/JointTrajectoryPoint"]
    duration = t["builtin_interfaces/msg/Duration"]
    points = [
        point(
            positions=np.asarray(p["positions"], dtype=np.float64),
            velocities=np.asarray(p["velocities"], dtype=np.float64),
            accelerations=np.asarray(p["accelerations"], dtype=np.float64),
            effort=np.asarray(p["effort"], dtype=np.float64),
            time_from_start=duration(**p["time_from_start"]),
        )
        for p in message["points"]
    ]
    return t[MSGTYPE](header=t["std_msgs/msg/Header"](**header_fields), joint_names=list(message["joint_names"]), points=points)
