"""What the benchmark peers (benches/numba_peer.py, benches/numpy_peer.py)
share: the arm read from its URDF (revolute and fixed joints, capsule links)
and the boxes from the task's scene, as plain arrays, and the task's
numbers. Nothing here calls reachrl's core.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

import numpy as np


def _rpy(rpy: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw to a rotation matrix: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _origin(el: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    if el is None:
        return np.zeros(3), np.eye(3)
    xyz = np.array([float(v) for v in el.get("xyz", "0 0 0").split()])
    rpy = np.array([float(v) for v in el.get("rpy", "0 0 0").split()])
    return xyz, _rpy(rpy)


@dataclass
class PeerArm:
    """A serial chain of revolute joints with capsule links, as arrays."""

    origin_p: np.ndarray  # (J, 3) joint origin translations
    origin_r: np.ndarray  # (J, 3, 3) joint origin rotations
    axis: np.ndarray  # (J, 3) unit axes
    q_index: np.ndarray  # (J,) configuration index, -1 for fixed joints
    shape_link: np.ndarray  # (S,) index of the link (joint j's child is link j + 1)
    shape_a: np.ndarray  # (S, 3) capsule core end points in the link frame
    shape_b: np.ndarray
    shape_r: np.ndarray  # (S,) radii


def arm_from_urdf(path: str | Path, base: str, tip: str) -> PeerArm:
    """The chain from ``base`` to ``tip`` of a URDF whose links are capsules."""
    root = ET.parse(path).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain, link = [], tip
    while link != base:
        j = by_child[link]
        chain.append(j)
        link = j.find("parent").get("link")
    chain.reverse()
    links = {el.get("name"): el for el in root.findall("link")}
    op, orr, ax, qi, sl, sa, sb, sr = [], [], [], [], [], [], [], []
    d = 0
    for k, j in enumerate(chain):
        p, r = _origin(j.find("origin"))
        op.append(p)
        orr.append(r)
        a = j.find("axis")
        v = np.array([float(x) for x in (a.get("xyz") if a is not None else "1 0 0").split()])
        ax.append(v / np.linalg.norm(v))
        if j.get("type") in ("revolute", "continuous"):
            qi.append(d)
            d += 1
        elif j.get("type") == "fixed":
            qi.append(-1)
        else:
            raise ValueError(f"the peer handles revolute and fixed joints, not {j.get('type')}")
        for col in links[j.find("child").get("link")].findall("collision"):
            cap = col.find("geometry/capsule")
            if cap is None:
                raise ValueError("the peer handles capsule links only")
            cp, cr = _origin(col.find("origin"))
            h = float(cap.get("length")) / 2
            sl.append(k + 1)
            sa.append(cp + cr @ np.array([0, 0, -h]))
            sb.append(cp + cr @ np.array([0, 0, h]))
            sr.append(float(cap.get("radius")))
    return PeerArm(
        np.array(op),
        np.array(orr),
        np.array(ax),
        np.array(qi, dtype=np.int64),
        np.array(sl, dtype=np.int64),
        np.array(sa),
        np.array(sb),
        np.array(sr),
    )


@dataclass
class PeerBoxes:
    """Box obstacles: world-to-box rotations, centres, half extents and world bounding boxes."""

    rt: np.ndarray  # (B, 3, 3)
    center: np.ndarray  # (B, 3)
    half: np.ndarray  # (B, 3)
    lo: np.ndarray  # (B, 3)
    hi: np.ndarray


def boxes_from_scene(scene) -> PeerBoxes:
    rts, cs, hs, los, his = [], [], [], [], []
    for b in scene.obstacles:
        r = _rpy(np.asarray(b.rpy, dtype=float))
        h = np.asarray(b.size, dtype=float) / 2
        ext = np.abs(r) @ h
        rts.append(r.T)
        cs.append(np.asarray(b.center, dtype=float))
        hs.append(h)
        los.append(cs[-1] - ext)
        his.append(cs[-1] + ext)
    return PeerBoxes(np.array(rts), np.array(cs), np.array(hs), np.array(los), np.array(his))


class PeerTask(ABC):
    """One task as the peers see it: the arm and boxes, the modulation
    basis (eq 5), the demonstrated command, the start, goal, limits and step,
    the reward's weights, and the slide's joint subsets ordered by size
    (largest first; in a size, enumeration order), group ``g`` holding rows
    ``group[g]:group[g + 1]``."""

    def __init__(self, task, urdf: str | Path, base: str, tip: str, c1: float, c2: float) -> None:
        self.arm = arm_from_urdf(urdf, base, tip)
        self.boxes = boxes_from_scene(task.scene)
        b = task.basis
        self.h, self.c = np.asarray(b.h), np.asarray(b.c)
        self.m1 = self.modulation(np.asarray(b.mu)[None])[0]
        self.start, self.goal = np.asarray(task.start, float), np.asarray(task.goal, float)
        lim = np.asarray(task.ds.joint_limits, float)
        self.qmin, self.qmax = lim[:, 0].copy(), lim[:, 1].copy()
        self.dt = float(task.ds.dt)
        self.c1, self.c2 = c1, c2
        s = len(self.start)
        masks = sorted(range(1, 2**s - 1), key=lambda m: -bin(m).count("1"))  # stable: enumeration order in a size
        self.subsets = np.array([[(m >> i) & 1 for i in range(s)] for m in masks], dtype=np.bool_)
        sizes = self.subsets.sum(axis=1)
        self.group = np.array([0, *np.flatnonzero(np.diff(sizes)) + 1, len(masks)], dtype=np.int64)

    def modulation(self, thetas: np.ndarray) -> np.ndarray:
        """Eq 5 for each set of means: (P, N, s)."""
        return np.einsum("nk,pnks->pns", self.h, thetas[:, None, :, :] + self.c[None])

    def score(self, thetas: np.ndarray) -> np.ndarray:
        """The reward of each set of means in ``thetas`` (P, K, s)."""
        return self.score_commands(self.modulation(thetas))

    @abstractmethod
    def score_commands(self, cmds: np.ndarray) -> np.ndarray:
        """The reward of each command (P, N, s): each peer's own rollouts."""

    def rewards(self, cmds: np.ndarray, final: np.ndarray) -> np.ndarray:
        """Eq 16 of each command and its rollout's final position."""
        sim = np.linalg.norm(cmds[:, :-1] - self.m1[None, :-1], axis=2).sum(axis=1)
        return -self.c1 * sim - self.c2 * np.linalg.norm(final - self.goal, axis=1)
