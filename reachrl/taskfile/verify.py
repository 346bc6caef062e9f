"""An independent check of a learned movement in a physics simulator:
``reachrl verify`` replays ``trajectory.csv`` in pybullet on the same URDF
(fingers and other links off the chain held as the task holds them) among
the same obstacles, under position control, and reports what a robot's
controller and the world would: per obstacle and link the closest distance
and any contact of the whole robot, how closely the joints tracked the
trajectory, and every row beyond a joint's position, velocity or
acceleration limit. pybullet comes with ``pip install 'reachrl[sim]'``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._io import read_json
from ..controllers.joint_trajectory import JointTrajectory
from ..world.scene import Box, Capsule, Cylinder, Shape, Sphere
from .load import TaskSetup, load_task

#: Simulator steps per trajectory row (pybullet's default step is 1/240 s;
#: the rows are 20 ms apart in the examples).
SUBSTEPS = 8
#: A row's limits are checked to this relative slack (the exported numbers
#: are the rollout's, rounded once more by the CSV).
SLACK = 1e-9


@dataclass(frozen=True)
class Verification:
    """What the simulator saw.

    Attributes
    ----------
    obstacles : list of dict
        Per obstacle: ``name``, the smallest ``distance_m`` of any link, that
        ``link`` and the ``time_s``, and ``contacts``: the rows at which any
        link touched it, with the links.
    tracking_error : float
        The largest difference between a commanded and a simulated joint
        position over the trajectory, rad (m).
    limit_violations : list of dict
        Rows beyond a joint's position limits, URDF velocity limit or the
        task's acceleration limit: ``row``, ``joint``, ``what``, ``value``, ``limit``.
    rows : int
    """

    obstacles: list[dict[str, Any]]
    tracking_error: float
    limit_violations: list[dict[str, Any]]
    rows: int

    @property
    def contacts(self) -> int:
        """Rows with a contact, over all obstacles."""
        return sum(len(o["contacts"]) for o in self.obstacles)

    @property
    def ok(self) -> bool:
        """No contact and no row beyond a limit."""
        return self.contacts == 0 and not self.limit_violations

    def to_dict(self) -> dict[str, Any]:
        return {**self.__dict__, "contacts": self.contacts, "ok": self.ok}


def _body(pb: Any, cid: int, shape: Shape) -> int:
    """A static pybullet body of one obstacle."""
    rpy = list(getattr(shape, "rpy", (0.0, 0.0, 0.0)))
    quat = pb.getQuaternionFromEuler(rpy)
    if isinstance(shape, Box):
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[s / 2 for s in shape.size], physicsClientId=cid)
    elif isinstance(shape, Sphere):
        col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=shape.radius, physicsClientId=cid)
    elif isinstance(shape, Capsule):
        col = pb.createCollisionShape(pb.GEOM_CAPSULE, radius=shape.radius, height=shape.length, physicsClientId=cid)
    elif isinstance(shape, Cylinder):
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=shape.radius, height=shape.length, physicsClientId=cid)
    else:  # pragma: no cover - the scene's shapes are the four above
        raise ValueError(f"no pybullet shape for {type(shape).__name__}")
    return int(pb.createMultiBody(0, col, basePosition=list(shape.center), baseOrientation=quat, physicsClientId=cid))


def verify(folder: str | os.PathLike[str], setup: TaskSetup | None = None) -> Verification:
    """Replay a ``reachrl learn`` folder's trajectory in pybullet.

    Returns
    -------
    Verification

    Raises
    ------
    ImportError
        Without pybullet (``pip install 'reachrl[sim]'``).
    ValueError
        For a folder that is not a learn folder.
    """
    try:
        import pybullet as pb
    except ImportError:
        raise ImportError("reachrl verify needs pybullet: pip install 'reachrl[sim]'") from None
    folder = Path(folder)
    if setup is None:
        marker = read_json(folder / "settings.json")
        if not isinstance(marker, dict) or not isinstance(marker.get("task_file"), str):
            raise ValueError(f"{folder}: not a reachrl learn folder (its settings.json names no task file)")
        setup = load_task(marker["task_file"])
    traj = JointTrajectory.load(folder)
    robot, scene = setup.task.robot, setup.task.scene
    assert robot is not None and scene is not None
    if traj.joint_names != robot.joint_names:
        raise ValueError(f"{folder}: the trajectory's joints {traj.joint_names} are not the task's {robot.joint_names}")
    settings = setup.settings["robot"]
    urdf = Path(settings["urdf"])
    cid = pb.connect(pb.DIRECT)
    try:
        for d in [urdf.parent, *(setup.path.parent / p for p in settings.get("package_dirs", []))]:
            pb.setAdditionalSearchPath(str(d), physicsClientId=cid)
        dt = float(traj.times[1] - traj.times[0])
        pb.setTimeStep(dt / SUBSTEPS, physicsClientId=cid)
        body = pb.loadURDF(str(urdf), useFixedBase=True, physicsClientId=cid)
        infos = [pb.getJointInfo(body, j, physicsClientId=cid) for j in range(pb.getNumJoints(body, physicsClientId=cid))]
        joint_index = {i[1].decode(): i[0] for i in infos}
        link_name = {i[0]: i[12].decode() for i in infos}
        link_name[-1] = pb.getBodyInfo(body, physicsClientId=cid)[0].decode()
        chain = [joint_index[n] for n in robot.joint_names]
        held = {j: v for _, _, joints in robot.attached_links for j, v in joints.items()}
        for name, value in held.items():
            pb.resetJointState(body, joint_index[name], value, physicsClientId=cid)
            pb.setJointMotorControl2(body, joint_index[name], pb.POSITION_CONTROL, targetPosition=value, physicsClientId=cid)
        for j, q in zip(chain, traj.positions[0], strict=True):
            pb.resetJointState(body, j, float(q), physicsClientId=cid)
        bodies = [_body(pb, cid, o) for o in scene.obstacles]
        # links fixed to the base and touching at the start are exempt, as in the learning
        exempt = {(link, ob) for link, ob in robot.base_touches(scene)}
        report: list[dict[str, Any]] = [
            {"name": o.name, "distance_m": np.inf, "link": None, "time_s": None, "contacts": []} for o in scene.obstacles
        ]
        tracking = 0.0
        for row, (t, q, v) in enumerate(zip(traj.times, traj.positions, traj.velocities, strict=True)):
            pb.setJointMotorControlArray(
                body, chain, pb.POSITION_CONTROL, targetPositions=q.tolist(), targetVelocities=v.tolist(), physicsClientId=cid
            )
            for _ in range(SUBSTEPS):
                pb.stepSimulation(physicsClientId=cid)
            actual = np.array([s[0] for s in pb.getJointStates(body, chain, physicsClientId=cid)])
            tracking = max(tracking, float(np.abs(actual - q).max()))
            for rep, ob_body, ob in zip(report, bodies, scene.obstacles, strict=True):
                touching = set()
                for p in pb.getClosestPoints(body, ob_body, 0.5, physicsClientId=cid):
                    name = link_name[p[3]]
                    if (name, ob.name) in exempt:
                        continue
                    if p[8] < rep["distance_m"]:
                        rep.update(distance_m=float(p[8]), link=name, time_s=float(t))
                    if p[8] < 0:
                        touching.add(name)
                if touching:
                    rep["contacts"].append({"row": row, "time_s": float(t), "links": sorted(touching)})
    finally:
        pb.disconnect(cid)
    for rep in report:
        if not np.isfinite(rep["distance_m"]):
            rep["distance_m"] = None  # farther than 0.5 m all along
    return Verification(report, tracking, _limit_rows(setup, traj), len(traj.times))


def _limit_rows(setup: TaskSetup, traj: JointTrajectory) -> list[dict[str, Any]]:
    """Every row and joint beyond a position, velocity or acceleration limit."""
    robot, ds = setup.task.robot, setup.task.ds
    assert robot is not None
    lo, hi = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    q, v, a = traj.positions, np.abs(traj.velocities), np.abs(traj.accelerations)
    slack = SLACK * (1 + np.maximum(np.abs(lo), np.abs(hi)))
    checks = [
        ("position", q, q < lo - slack, lo),
        ("position", q, q > hi + slack, hi),
        ("velocity", v, v > robot.velocity_limits * (1 + SLACK), robot.velocity_limits),
    ]
    if ds.acceleration_limits is not None:
        checks.append(("acceleration", a, a > ds.acceleration_limits * (1 + SLACK), ds.acceleration_limits))
    return [
        {"row": int(row), "joint": robot.joint_names[j], "what": what, "value": float(values[row, j]), "limit": float(bound[j])}
        for what, values, beyond, bound in checks
        for row, j in np.argwhere(beyond)
    ]
