"""Write the worked example's files: the seven-joint arm's collision meshes
(``urdf/arm7/meshes/*.stl``) and its demonstrations
(``examples/tasks/arm7_demos.csv``).

The meshes are convex capsules around each link, as binary STL. The
demonstrations are eight reaches of the hand across the table, from
(0.50, -0.35, 0.30) to (0.50, 0.35, 0.30), each a minimum-jerk path with its
own small start, goal and lift (1-3 cm), turned into joint angles by
posture-resolved inverse kinematics: a stand-in for recorded
kinesthetic demonstrations. Run from the repository root::

    python examples/tasks/make_arm7.py

The files it writes are committed; a test checks that it rewrites them
unchanged.
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
URDF = ROOT / "urdf" / "arm7" / "arm7.urdf"
MESHES = ROOT / "urdf" / "arm7" / "meshes"
DEMOS = ROOT / "examples" / "tasks" / "arm7_demos.csv"

#: Each link's capsule in its own frame: (radius, segment start z, segment end z), metres.
CAPSULES = {
    "link0": (0.080, 0.000, 0.080),
    "link1": (0.070, 0.000, 0.150),
    "link2": (0.065, 0.000, 0.150),
    "link3": (0.065, 0.000, 0.130),
    "link4": (0.060, 0.000, 0.150),
    "link5": (0.060, 0.000, 0.130),
    "link6": (0.055, 0.000, 0.040),
    "link7": (0.040, 0.030, 0.120),
}
#: The hand point: the gripper's centre, 10 cm beyond the flange.
TIP_OFFSET = (0.0, 0.0, 0.10)
START = np.array([0.50, -0.35, 0.30])
GOAL = np.array([0.50, 0.35, 0.30])
#: The posture toward which IK resolves the redundancy: elbow up and bent, hand pointing down.
REST = np.array([0.0, 0.5, 0.0, -1.4, 0.0, 1.2, 0.0])
DT = 0.02


def capsule_mesh(radius: float, z0: float, z1: float, around: int = 16, rings: int = 4) -> np.ndarray:
    """Triangles (M, 3, 3) of a convex capsule along z from ``z0`` to ``z1``,
    wound counter-clockwise seen from outside."""
    phi = np.linspace(0.0, 2 * np.pi, around, endpoint=False)
    # latitude rings: bottom pole, lower cap rings, upper cap rings, top pole
    lat = np.linspace(-np.pi / 2, 0.0, rings + 1)[1:]
    rows = [(r * np.cos(a), z0 + r * np.sin(a)) for r, a in ((radius, a) for a in lat)]
    rows += [(radius * np.cos(a), z1 + radius * np.sin(a)) for a in -lat[::-1]]
    ring = [np.column_stack([rr * np.cos(phi), rr * np.sin(phi), np.full(around, z)]) for rr, z in rows]
    bottom, top = np.array([0.0, 0.0, z0 - radius]), np.array([0.0, 0.0, z1 + radius])
    tris = []
    for i in range(around):
        j = (i + 1) % around
        tris.append((bottom, ring[0][j], ring[0][i]))
        for lo, hi in zip(ring[:-1], ring[1:]):
            tris.append((lo[i], lo[j], hi[j]))
            tris.append((lo[i], hi[j], hi[i]))
        tris.append((ring[-1][i], ring[-1][j], top))
    return np.array(tris)


def write_stl(path: Path, triangles: np.ndarray, name: str) -> None:
    """Binary STL: an 80-byte header, the count, then normal and corners per triangle (float32)."""
    header = f"reachrl arm7 {name} collision capsule".encode().ljust(80, b" ")
    out = [header, struct.pack("<I", len(triangles))]
    for t in triangles:
        n = np.cross(t[1] - t[0], t[2] - t[0])
        n = n / np.linalg.norm(n)
        out.append(struct.pack("<12fH", *n, *t[0], *t[1], *t[2], 0))
    path.write_bytes(b"".join(out))


def write_meshes(folder: Path = MESHES) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, (r, z0, z1) in CAPSULES.items():
        write_stl(folder / f"{name}.stl", capsule_mesh(r, z0, z1), name)


def demonstrations(count: int = 8, seed: int = 0):  # type: ignore[no-untyped-def]
    """The example's demonstrations (a ``reachrl.Demonstrations``)."""
    from reachrl import Demonstrations, Robot
    from reachrl.paper.tasks import hand_path

    arm = Robot.from_urdf(URDF, tip_offset=TIP_OFFSET, package_dirs=[ROOT / "urdf"])
    rng = np.random.default_rng(seed)
    first = arm.ik_posture(START, REST, REST, max_iterations=3000)
    if not first.reached:
        raise RuntimeError(f"the start {START} is out of reach")
    demos = []
    for _ in range(count):
        n = int(round(rng.uniform(1.8, 2.2) / DT)) + 1
        start = START + rng.normal(scale=0.005, size=3)
        goal = GOAL + rng.normal(scale=0.005, size=3)
        path = hand_path(start, goal, lift=rng.uniform(0.01, 0.03), peak=rng.uniform(0.4, 0.6), n=n)
        q = first.q
        rows = np.empty((n, arm.dof))
        for i, p in enumerate(path):
            res = arm.ik_posture(p, q, REST, max_iterations=200)
            if res.residual > 1e-6:
                raise RuntimeError(f"demonstration sample {i} at {p} is out of reach")
            q = res.q
            rows[i] = q
        demos.append(rows)
    return Demonstrations(demos, DT, arm.joint_names)


def main() -> int:
    write_meshes()
    demonstrations().save(DEMOS)
    print(f"wrote {MESHES}/*.stl and {DEMOS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
