"""URDF kinematics against independent truth: pinocchio on real third-party
URDFs (pybullet_data), the HOAP-3 manual's figures, finite differences; IK;
and the errors a bad robot description gets."""

import os

import numpy as np
import pinocchio as pin
import pybullet_data
import pytest

import reachrl
from reachrl import Robot, Scene, URDFError

THIRD_PARTY = [
    ("kuka_iiwa/model.urdf", {}),
    ("xarm/xarm6_robot.urdf", {}),
    ("franka_panda/panda.urdf", {"tip_link": "panda_hand"}),
]


MIXED_JOINTS = """<robot name="mixed">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l1"/>
  <joint name="slide" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0.05" rpy="0 0.4 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.3" effort="1" velocity="1"/></joint>
  <link name="l2"/>
  <joint name="fixed" type="fixed"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.1 0" rpy="1.0 0 -0.3"/></joint>
  <link name="l3"/>
  <joint name="spin" type="continuous"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.05 0.05 0.1" rpy="0 0 0.2"/><axis xyz="0 0 1"/></joint>
  <link name="l4"/>
  <joint name="j4" type="revolute"><parent link="l4"/><child link="tip"/>
    <origin xyz="0.15 0 0" rpy="-0.5 0.1 0"/><axis xyz="1 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="tip"/>
</robot>"""


def pin_model(path=None, text=None):
    if text is not None:
        return pin.buildModelFromXML(text)
    return pin.buildModelFromUrdf(path)


def pin_q(model, robot, q):
    """Our configuration as pinocchio's (other joints at zero, continuous as cos/sin)."""
    qp = pin.neutral(model)
    for name, value in zip(robot.joint_names, q):
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:
            qp[j.idx_q : j.idx_q + 2] = [np.cos(value), np.sin(value)]
        else:
            qp[j.idx_q] = value
    return qp


def check_against_pinocchio(robot, model, n=200, seed=0):
    data = model.createData()
    rng = np.random.default_rng(seed)
    lim = np.clip(robot.joint_limits, -np.pi, np.pi)
    frames = [model.getFrameId(name) for name in robot.link_names]
    tip = frames[-1]
    vcols = [model.joints[model.getJointId(name)].idx_v for name in robot.joint_names]
    for _ in range(n):
        q = rng.uniform(lim[:, 0], lim[:, 1])
        qp = pin_q(model, robot, q)
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        ours = robot.link_poses(q)
        for k, fid in enumerate(frames):
            np.testing.assert_allclose(ours[k], data.oMf[fid].homogeneous, atol=1e-9, err_msg=robot.link_names[k])
        np.testing.assert_allclose(robot.fk(q), data.oMf[tip].homogeneous, atol=1e-9)
        J = pin.computeFrameJacobian(model, data, qp, tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3, vcols]
        np.testing.assert_allclose(robot.jacobian(q), J, atol=1e-9)


@pytest.mark.parametrize("urdf,kw", THIRD_PARTY)
def test_fk_and_jacobian_match_pinocchio_on_third_party_robots(urdf, kw):
    path = os.path.join(pybullet_data.getDataPath(), urdf)
    robot = Robot.from_urdf(path, ignore_meshes=True, **kw)
    assert robot.ignored_mesh_links  # these robots ship mesh collision geometry
    check_against_pinocchio(robot, pin_model(path))


def test_fk_matches_pinocchio_with_prismatic_continuous_and_fixed_joints():
    robot = Robot.from_urdf_string(MIXED_JOINTS)
    assert robot.dof == 4 and robot.joint_names == ["j1", "slide", "spin", "j4"]
    assert np.isinf(robot.joint_limits[2]).all()
    check_against_pinocchio(robot, pin_model(text=MIXED_JOINTS), n=300, seed=5)


def test_jacobian_matches_finite_differences():
    robot = Robot.from_urdf_string(MIXED_JOINTS, tip_offset=(0.02, -0.01, 0.03))
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-0.9, 0.9, size=4) * [1, 0.1, 1, 1]
        J = robot.jacobian(q)
        h = 1e-6
        fd = np.column_stack([(robot.hand_position(q + h * e) - robot.hand_position(q - h * e)) / (2 * h) for e in np.eye(4)])
        np.testing.assert_allclose(J, fd, atol=1e-8)


def test_hoap3_matches_the_manual():
    arm = Robot.hoap3()
    assert arm.dof == 4
    assert arm.joint_names == ["shoulder_pitch", "shoulder_roll", "humeral_roll", "elbow"]
    np.testing.assert_allclose(np.degrees(arm.joint_limits), [[-90, 150], [-95, 0], [-90, 90], [-114, 0]], atol=1e-9)
    hand = lambda *deg: arm.hand_position(np.radians(deg))
    np.testing.assert_allclose(hand(0, 0, 0, 0), [0.282, -0.111, 0.0], atol=1e-12)
    np.testing.assert_allclose(hand(90, 0, 0, 0), [0.0, -0.111, -0.282], atol=1e-12)  # hangs down
    np.testing.assert_allclose(hand(0, -90, 0, 0), [0.0, -0.393, 0.0], atol=1e-12)  # abducted outward
    np.testing.assert_allclose(hand(0, 0, 0, -90), [0.111, -0.111, 0.171], atol=1e-12)  # forearm up
    assert arm.collision_links == ["upper_arm", "forearm"]


def test_ik_reaches_reachable_targets_and_reports_unreachable():
    arm = Robot.hoap3()
    rng = np.random.default_rng(2)
    lim = arm.joint_limits
    for _ in range(100):
        q_true = rng.uniform(lim[:, 0], lim[:, 1])
        target = arm.hand_position(q_true)
        res = arm.ik(target, q0=np.zeros(4))
        assert res.reached, res
        assert np.linalg.norm(arm.hand_position(res.q) - target) < 1e-4
        assert np.all(res.q >= lim[:, 0]) and np.all(res.q <= lim[:, 1])
    far = arm.ik([0.5, -0.111, 0.0])  # 0.5 m from the shoulder, arm is 0.282 m
    assert not far.reached and far.residual > 0.2
    assert np.all(far.q >= lim[:, 0]) and np.all(far.q <= lim[:, 1])
    # the left side of the body is out of the right arm's joint range
    behind = arm.ik([-0.15, 0.1, 0.0])
    assert not behind.reached


def test_bad_robot_inputs_raise_clear_errors(tmp_path):
    with pytest.raises(URDFError, match="cannot read URDF"):
        Robot.from_urdf_string("<robot name='x'><link name='a'>")
    with pytest.raises(URDFError, match='tip link "nope"'):
        Robot.from_urdf_string(MIXED_JOINTS, tip_link="nope")
    with pytest.raises(URDFError, match='base link "ghost"'):
        Robot.from_urdf_string(MIXED_JOINTS, base_link="ghost")
    with pytest.raises(URDFError, match='no chain from base link "l3" to tip link "l1"'):
        Robot.from_urdf_string(MIXED_JOINTS, base_link="l3", tip_link="l1")
    no_limits = MIXED_JOINTS.replace('<limit lower="-1" upper="1" effort="1" velocity="1"/>', "")
    with pytest.raises(URDFError, match='joint "j4" needs limits'):
        Robot.from_urdf_string(no_limits)
    mesh = MIXED_JOINTS.replace(
        '<link name="l2"/>', '<link name="l2"><collision><geometry><mesh filename="x.stl"/></geometry></collision></link>'
    )
    with pytest.raises(URDFError, match=r'link "l2": mesh file x\.stl .*does not exist'):
        Robot.from_urdf_string(mesh)
    assert Robot.from_urdf_string(mesh, ignore_meshes=True).ignored_mesh_links == ["l2"]
    with pytest.raises(FileNotFoundError, match="cannot read URDF"):
        Robot.from_urdf(tmp_path / "missing.urdf")
    arm = Robot.hoap3()
    with pytest.raises(ValueError, match=r"q must have shape \(4,\)"):
        arm.fk([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="not finite"):
        arm.fk([0.0, np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"q must have shape \(n, 4\)"):
        arm.in_collision(np.zeros((3, 5)), Scene())
    with pytest.raises(ValueError, match="robot"):
        reachrl.DynamicalSystem(robot=arm).rollout(np.zeros(4), np.zeros(4), scene=Scene())
    assert issubclass(URDFError, ValueError)
