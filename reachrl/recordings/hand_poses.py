"""Demonstrations given as the hand's poses (a motion-capture or a
teleoperation log), turned into joint angles by IK that follows position and
orientation sample by sample.

The CSV has the columns ``demo``, ``t``, ``x``, ``y``, ``z`` (the hand point,
metres, in the robot's base frame) and optionally ``qx``, ``qy``, ``qz``,
``qw`` (the hand frame's orientation as a quaternion, the order of ROS
messages); without them only the position is followed, the redundancy
settled toward a rest posture.
"""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import ArrayLike

from ..imitation.recording import RecordedDemo, Recording
from ..world.robot import Robot

POSITION = ("x", "y", "z")
ORIENTATION = ("qx", "qy", "qz", "qw")


def is_pose_csv(path: str | os.PathLike[str]) -> bool:
    """Whether a CSV's header names hand-pose columns (``x, y, z``) rather than joints."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        header = [h.strip() for h in fh.readline().split(",")]
    return all(c in header for c in POSITION)


def read_hand_poses(path: str | os.PathLike[str]) -> Recording:
    """A CSV of hand poses as a recording whose columns are ``x, y, z`` and,
    when the file has them, ``qx, qy, qz, qw``.

    Raises
    ------
    ValueError
        For a missing column, or an orientation that is not a unit
        quaternion (to 1e-3), naming the demonstration and line.
    """
    rec = Recording.from_csv(path)
    has = [c for c in ORIENTATION if c in rec.joint_names]
    if has and len(has) != 4:
        raise ValueError(f"{path}: an orientation needs the four columns {list(ORIENTATION)}, got {has}")
    rec = rec.select([*POSITION, *(ORIENTATION if has else ())])
    if has:
        for d in rec.demos:
            norm = np.linalg.norm(d.positions[:, 3:], axis=1)
            bad = np.flatnonzero(~(np.abs(norm - 1.0) <= 1e-3))
            if len(bad):
                i = bad[0]
                raise ValueError(
                    f"{path}: {d.label}, line {int(d.rows[i])}: the quaternion {d.positions[i, 3:].tolist()} has "
                    f"length {norm[i]:.6g}, not 1"
                )
    return rec


def joint_recording(
    robot: Robot, poses: Recording, q0: ArrayLike | None = None, rest: ArrayLike | None = None, **ik: float
) -> Recording:
    """Each demonstration of hand poses as joint angles at the same times.

    Every demonstration starts from ``q0`` (default: ``rest``, else the
    middle of the limits) with :meth:`Robot.ik`'s restarts, and follows its
    samples continuously (:meth:`Robot.ik_path`).

    Parameters
    ----------
    robot : Robot
    poses : Recording
        As :func:`read_hand_poses` returns.
    q0, rest : (dof,) array_like, optional
        The first solve's start; the posture the redundancy settles toward.
    **ik
        Options of :meth:`Robot.ik_path` (``max_jump``) and :meth:`Robot.ik`.

    Returns
    -------
    Recording
        Columns named as the robot's joints.

    Raises
    ------
    ValueError
        Naming the demonstration and line the arm cannot follow.
    """
    oriented = poses.joint_names[3:] == list(ORIENTATION)
    demos = []
    for d in poses.demos:
        try:
            q = robot.ik_path(
                d.positions[:, :3], d.positions[:, 3:7] if oriented else None, q0=q0 if q0 is not None else rest, rest=rest, **ik
            )
        except ValueError as exc:
            msg = str(exc)
            if msg.startswith("sample "):
                i = int(msg.split()[1].rstrip(":"))
                msg = f"{poses.row_kind} {int(d.rows[i])}{msg[msg.index(':') :]}"
            raise ValueError(f"{poses.source}: {d.label}, {msg}") from None
        demos.append(RecordedDemo(d.times, q, d.rows, d.label))
    return Recording(demos, robot.joint_names, poses.source, poses.row_kind)
