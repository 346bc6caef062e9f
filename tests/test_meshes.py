"""Mesh collision geometry: URDFs as third parties ship them (pybullet_data's
KUKA iiwa and Franka Panda, example-robot-data's UR5) load as they are, and
their links are collision-tested as pybullet tests them (convex hulls of the
meshes); a hull's distances match an exact reference; bad meshes are refused
with the file named."""

import os
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data
import pytest
from problems import still_basis

import reachrl
from reachrl import Box, NACConfig, Robot, Scene, Sphere, URDFError

DATA = Path(pybullet_data.getDataPath())


def example_robot_data() -> Path:
    import cmeel

    return Path(cmeel.__file__).parent.parent / "cmeel.prefix" / "share"


UR5 = "example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
ROBOTS = [
    ("kuka_iiwa/model.urdf", {}),
    ("franka_panda/panda.urdf", {"tip_link": "panda_hand"}),
    (UR5, {"tip_link": "ee_link"}),
]


def load(urdf, kw):
    if urdf == UR5:
        share = example_robot_data()
        return Robot.from_urdf(share / urdf, package_dirs=[share], **kw), share / urdf, share
    return Robot.from_urdf(DATA / urdf, **kw), DATA / urdf, DATA


@pytest.mark.parametrize("urdf,kw", ROBOTS, ids=[u.split("/")[-1] for u, _ in ROBOTS])
def test_mesh_links_collide_as_pybullet_says(urdf, kw):
    robot, path, search = load(urdf, kw)
    assert robot.ignored_mesh_links == [] and len(robot.collision_links) >= 6
    cid = pb.connect(pb.DIRECT)
    try:
        pb.setAdditionalSearchPath(str(search), physicsClientId=cid)
        body = pb.loadURDF(str(path), useFixedBase=True, physicsClientId=cid)
        infos = [pb.getJointInfo(body, j, physicsClientId=cid) for j in range(pb.getNumJoints(body, physicsClientId=cid))]
        link_index = {i[12].decode(): i[0] for i in infos}
        joint_index = {i[1].decode(): i[0] for i in infos}
        links = [link_index[name] for name in robot.collision_links]
        rng = np.random.default_rng(1)
        lim = np.clip(robot.joint_limits, -np.pi, np.pi)
        checked = 0
        for _ in range(300):
            q = rng.uniform(lim[:, 0], lim[:, 1])
            for name, v in zip(robot.joint_names, q, strict=True):
                pb.resetJointState(body, joint_index[name], v, physicsClientId=cid)
            centre, half, rpy = (
                rng.uniform([-0.6, -0.6, -0.1], [0.6, 0.6, 1.0]),
                rng.uniform(0.02, 0.15, 3),
                rng.uniform(-1, 1, 3),
            )
            shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half.tolist(), physicsClientId=cid)
            quat = pb.getQuaternionFromEuler(rpy.tolist())
            box = pb.createMultiBody(0, shape, basePosition=centre.tolist(), baseOrientation=quat, physicsClientId=cid)
            near = [p[8] for link in links for p in pb.getClosestPoints(body, box, 2.0, linkIndexA=link, physicsClientId=cid)]
            pb.removeBody(box, physicsClientId=cid)
            theirs = min(near, default=2.0)
            if abs(theirs) <= 0.005:  # too close to contact to call
                continue
            checked += 1
            scene = Scene([Box(centre, 2 * half, rpy)])
            assert robot.in_collision(q, scene) == (theirs < 0), (q, centre, theirs)
            if theirs > 0:  # pybullet's convex shapes carry a 1 mm margin
                assert robot.distance(q, scene) == pytest.approx(theirs, abs=1.5e-3)
        assert checked > 200
    finally:
        pb.disconnect(cid)


CUBE_OBJ = "\n".join(
    [f"v {x} {y} {z}" for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    + ["f 1 2 4 3", "f 5 7 8 6", "f 1 5 6 2", "f 3 4 8 7", "f 1 3 7 5", "f 2 6 8 4"]
)


def cube_arm(mesh: str = "cube.obj", scale: str = "0.05 0.02 0.1") -> str:
    return f"""<robot name="cube_arm"><link name="base"/>
      <link name="cube"><collision><origin xyz="0.3 0 0"/>
        <geometry><mesh filename="{mesh}" scale="{scale}"/></geometry></collision></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="cube"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>"""


def test_a_hulls_distances_match_the_exact_box_distance(tmp_path):
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    robot = Robot.from_urdf_string(cube_arm(), base_dir=tmp_path)
    half = np.array([0.05, 0.02, 0.1])
    rng = np.random.default_rng(2)
    for _ in range(200):
        q = rng.uniform(-3, 3, size=1)
        c, s = np.cos(q[0]), np.sin(q[0])
        centre = np.array([0.3 * c, 0.3 * s, 0.0])
        p = centre + rng.normal(scale=0.2, size=3)
        r = 0.01
        local = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) @ (p - centre)  # the point in the cube's frame
        exact = max(0.0, np.linalg.norm(np.maximum(np.abs(local) - half, 0.0)) - r)
        got = robot.distance(q, Scene([Sphere(p, r)]))
        assert got == pytest.approx(exact, abs=1e-9)


def binary_stl(path: Path, triangles: np.ndarray) -> None:
    """Write triangles (T x 3 x 3) as a binary STL file."""
    rec = np.zeros(len(triangles), dtype=[("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attr", "<u2")])
    rec["corners"] = triangles
    path.write_bytes(b"\0" * 80 + np.uint32(len(triangles)).tobytes() + rec.tobytes())


def test_a_200k_triangle_sphere_loads_and_measures_as_a_sphere(tmp_path):
    # a unit UV sphere of 199 200 triangles: 99 600 vertices, every one on its hull
    n_u, n_v = 400, 250
    u = np.linspace(0, 2 * np.pi, n_u, endpoint=False)
    v = np.linspace(0.01, np.pi - 0.01, n_v)
    grid = np.stack([np.outer(np.sin(v), np.cos(u)), np.outer(np.sin(v), np.sin(u)), np.outer(np.cos(v), np.ones(n_u))], -1)
    a, b = grid[:-1], np.roll(grid[:-1], -1, axis=1)
    c, d = grid[1:], np.roll(grid[1:], -1, axis=1)
    triangles = np.concatenate([np.stack([a, b, c], -2), np.stack([b, d, c], -2)]).reshape(-1, 3, 3)
    assert len(triangles) == 199_200
    binary_stl(tmp_path / "sphere.stl", triangles)
    robot = Robot.from_urdf_string(cube_arm("sphere.stl", "0.05 0.05 0.05"), base_dir=tmp_path)
    rng = np.random.default_rng(4)
    touched = 0
    for _ in range(100):
        q = rng.uniform(-3, 3, size=1)
        centre = np.array([0.3 * np.cos(q[0]), 0.3 * np.sin(q[0]), 0.0])
        box = rng.normal(scale=0.06, size=3) + centre
        half = rng.uniform(0.01, 0.05, size=3)
        # the sphere's distance to the box is its centre's minus the radius; the
        # facets lie within 3e-6 m of the sphere, and GJK on a hull this dense
        # can stop short of convergence at an upper bound (measured: up to
        # 1.4e-5 m over 148 free poses, 90 % within 2.5e-6)
        to_centre = float(np.linalg.norm(np.maximum(np.abs(centre - box) - half, 0.0)))
        scene = Scene([Box(box, 2 * half)])
        assert robot.distance(q, scene) == pytest.approx(max(0.0, to_centre - 0.05), abs=2e-5)
        if abs(to_centre - 0.05) > 2e-5:
            assert robot.in_collision(q, scene) == (to_centre < 0.05)
        touched += to_centre < 0.05
    assert 10 < touched < 90


def test_bad_meshes_are_refused_with_the_file_named(tmp_path):
    with pytest.raises(URDFError, match=r'link "cube": mesh file .*cube\.obj .* does not exist'):
        Robot.from_urdf_string(cube_arm(), base_dir=tmp_path)
    (tmp_path / "bad.stl").write_bytes(b"solid x\n facet normal 0 0 1\n garbage\n")
    with pytest.raises(URDFError, match=r"bad\.stl"):
        Robot.from_urdf_string(cube_arm("bad.stl"), base_dir=tmp_path)
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(URDFError, match=r"tri\.obj has 3 vertices; a collision hull needs at least 4"):
        Robot.from_urdf_string(cube_arm("tri.obj"), base_dir=tmp_path)
    with pytest.raises(URDFError, match='package "nowhere" not found'):
        Robot.from_urdf_string(cube_arm("package://nowhere/cube.obj"), package_dirs=[tmp_path])
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    with pytest.raises(URDFError, match="mesh scale"):
        Robot.from_urdf_string(cube_arm(scale="0 1 1"), base_dir=tmp_path)
    # package:// names resolve inside package_dirs
    pkg = tmp_path / "my_robot" / "meshes"
    pkg.mkdir(parents=True)
    (pkg / "cube.obj").write_text(CUBE_OBJ)
    robot = Robot.from_urdf_string(cube_arm("package://my_robot/meshes/cube.obj"), package_dirs=[tmp_path])
    assert robot.collision_links == ["cube"]


def test_obstacles_with_no_collision_geometry_are_refused():
    iiwa = Robot.from_urdf(DATA / "kuka_iiwa/model.urdf", ignore_meshes=True)
    assert iiwa.collision_links == [] and "lbr_iiwa_link_1" in iiwa.ignored_mesh_links
    ds = reachrl.DynamicalSystem(robot=iiwa)
    # one component, no modulation: the refusal comes before any learning
    basis = still_basis(ds)
    wall = Scene([Box([0.5, 0.0, 0.5], [0.1, 0.1, 0.1])])
    task = reachrl.Task(basis, np.zeros(7), np.full(7, 0.1), ds, iiwa, wall)
    with pytest.raises(ValueError, match="no collision geometry .*mesh links ignored: lbr_iiwa_link"):
        reachrl.learn(task, NACConfig(max_trials=5))
    # without obstacles the same robot learns (nothing to collide with)
    assert reachrl.learn(reachrl.Task(basis, np.zeros(7), np.zeros(7), ds, iiwa, Scene()), NACConfig(max_trials=5)).trials >= 1


def test_mesh_robots_travel_to_other_processes(tmp_path):
    import pickle

    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    (tmp_path / "arm.urdf").write_text(cube_arm())
    robot = Robot.from_urdf(tmp_path / "arm.urdf")
    back = pickle.loads(pickle.dumps(robot))
    scene = Scene([Sphere([0.3, 0.0, 0.2], 0.05)])
    assert back.distance([0.0], scene) == robot.distance([0.0], scene)
    assert os.path.isfile(tmp_path / "cube.obj")


def test_a_third_party_seven_joint_arm_learns_a_clear_path_with_the_defaults():
    """pybullet_data's iiwa with its own meshes, demonstrations that barely
    vary (5 mm), a plate on the path: the default settings find a path that
    never touches it (`examples/tasks/new_robot_study.py` measures 8 of 8)."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples" / "tasks"))
    from new_robot_study import iiwa_task

    task = iiwa_task()
    assert task.rollout().blocked.any()  # the unlearned movement runs into the plate
    results = reachrl.learn_many(task, NACConfig(max_trials=3000), runs=2, seed=0, progress=False)
    for r in results:
        assert r.success and r.ds_distance < 0.05
        q = r.ds_trajectory.positions
        assert not r.ds_trajectory.blocked.any()
        assert (np.asarray(task.robot.distance(q, task.scene)) > 0).all()


def test_a_mesh_arm_learns_the_same_on_any_threads():
    """A hull pair keeps witnesses of its last queries; they are forgotten
    at each rollout's start, so a learner whose trials run ahead on other
    threads' lanes learns what it learns alone."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples" / "tasks"))
    from new_robot_study import iiwa_task

    task = iiwa_task()
    config = NACConfig(max_trials=80)
    one = reachrl.learn(task, config, seed=1, threads=1)
    assert one.updates > 0
    for threads in (2, 3):
        r = reachrl.learn(task, config, seed=1, threads=threads)
        assert (r.trials, r.updates) == (one.trials, one.updates)
        np.testing.assert_array_equal(r.rewards, one.rewards)
        np.testing.assert_array_equal(r.ds_trajectory.positions, one.ds_trajectory.positions)
    [many] = reachrl.learn_many(task, config, runs=1, seed=1, threads=1, progress=False)
    np.testing.assert_array_equal(many.rewards, one.rewards)
    # the path's clearance skips states a bound proves farther: still the least of them all
    for path, clearance in ((one.ds_trajectory, one.ds_clearance), (one.modulation_trajectory, one.modulation_clearance)):
        assert clearance == np.min(task.robot.distance(path.positions, task.scene))


def test_the_whole_panda_is_tested_fingers_included_as_pybullet_says():
    """The fingers hang off panda_hand by their own joints: held open at
    0.04 m (the second mimics the first), they are tested where pybullet
    puts them, and a wall at finger height touches them."""
    held = {"panda_finger_joint1": 0.04}
    robot = Robot.from_urdf(DATA / "franka_panda/panda.urdf", tip_link="panda_grasptarget", fixed_joints=held)
    assert [a[0] for a in robot.attached_links] == ["panda_leftfinger", "panda_rightfinger"]
    assert robot.attached_links[1][2] == {"panda_finger_joint2": 0.04}  # the mimic joint follows
    assert robot.base_links == ["panda_link0"]
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(DATA / "franka_panda/panda.urdf"), useFixedBase=True, physicsClientId=cid)
        infos = [pb.getJointInfo(body, j, physicsClientId=cid) for j in range(pb.getNumJoints(body, physicsClientId=cid))]
        joint_index = {i[1].decode(): i[0] for i in infos}
        fingers = [i[0] for i in infos if i[12].decode().endswith("finger")]
        for name in ("panda_finger_joint1", "panda_finger_joint2"):
            pb.resetJointState(body, joint_index[name], 0.04, physicsClientId=cid)
        rng = np.random.default_rng(3)
        lim = np.clip(robot.joint_limits, -np.pi, np.pi)
        checked = blocked_by_fingers = 0
        for _ in range(200):
            q = rng.uniform(lim[:, 0], lim[:, 1])
            for name, v in zip(robot.joint_names, q, strict=True):
                pb.resetJointState(body, joint_index[name], v, physicsClientId=cid)
            tip = robot.hand_position(q)
            centre, half = tip + rng.uniform(-0.08, 0.08, 3), rng.uniform(0.005, 0.03, 3)
            shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half.tolist(), physicsClientId=cid)
            box = pb.createMultiBody(0, shape, basePosition=centre.tolist(), physicsClientId=cid)
            near = [p[8] for f in fingers for p in pb.getClosestPoints(body, box, 1.0, linkIndexA=f, physicsClientId=cid)]
            pb.removeBody(box, physicsClientId=cid)
            theirs = min(near, default=1.0)
            if abs(theirs) <= 0.005:
                continue
            checked += 1
            scene = Scene([Box(centre, 2 * half)])
            touching = {link for link, _ in robot.touches(q, scene)}
            assert bool(touching & {"panda_leftfinger", "panda_rightfinger"}) == (theirs < 0), (q, centre, theirs, touching)
            blocked_by_fingers += theirs < 0
        assert checked > 100 and blocked_by_fingers > 10
    finally:
        pb.disconnect(cid)
