"""Collision tests of the arm's links: analytic distances, batched queries,
and rollouts blocked by a wall against the NumPy reference."""

import numpy as np
import pytest
import reference as ref
from problems import still_basis

import reachrl
from reachrl import Box, Capsule, Cylinder, Robot, Scene, Sphere


def test_collision_analytic_cases():
    arm = Robot.hoap3()
    q0 = np.zeros(4)
    # forearm at q = 0: segment x in [0.111, 0.282], y = -0.111, z = 0, radius 0.022
    for gap in [0.05, 0.01, 0.001]:
        plate = Box(center=[0.2, -0.111, 0.022 + gap + 0.005], size=[0.04, 0.04, 0.01])
        assert arm.distance(q0, Scene([plate])) == pytest.approx(gap, abs=1e-9)
        assert not arm.in_collision(q0, Scene([plate]))
    touching = Box(center=[0.2, -0.111, 0.022 + 0.005 - 1e-6], size=[0.04, 0.04, 0.01])
    assert arm.in_collision(q0, Scene([touching]))
    inside = Sphere(center=[0.2, -0.111, 0.0], radius=0.003, name="pea")
    assert arm.in_collision(q0, Scene([inside]))
    assert arm.distance(q0, Scene([inside])) == 0.0
    assert arm.touches(q0, Scene([inside])) == [("forearm", "pea")]
    # a vertical cylinder beside the upper arm, axis along z: distance is the radial gap
    post = Cylinder(center=[0.05, -0.111 - 0.025 - 0.03 - 0.01, 0.0], radius=0.01, length=0.2)
    assert arm.distance(q0, Scene([post])) == pytest.approx(0.03, abs=1e-9)
    # a capsule lying along y (rolled 90 deg) crossing the forearm's tip region
    bar = Capsule(center=[0.25, -0.111, 0.05], radius=0.01, length=0.1, rpy=[np.pi / 2, 0, 0])
    assert arm.distance(q0, Scene([bar])) == pytest.approx(0.05 - 0.022 - 0.01, abs=1e-9)


def test_distance_matches_analytic_segment_distance_for_random_poses():
    """Capsule-sphere distance is a point-segment distance minus radii: compare
    the arm's forearm against spheres in random configurations."""
    arm = Robot.hoap3()
    rng = np.random.default_rng(3)
    lim = arm.joint_limits
    for _ in range(100):
        q = rng.uniform(lim[:, 0], lim[:, 1])
        poses = arm.link_poses(q)
        elbow, hand = poses[4][:3, 3], poses[5][:3, 3]
        shoulder = poses[3][:3, 3]
        c = hand + rng.normal(scale=0.1, size=3)
        r = 0.01

        def seg(a, b, radius, c=c, r=r):
            t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0, 1)
            return np.linalg.norm(c - (a + t * (b - a))) - radius - r

        expected = max(0.0, min(seg(elbow, hand, 0.022), seg(shoulder, elbow, 0.025)))
        got = arm.distance(q, Scene([Sphere(c, r)]))
        assert got == pytest.approx(expected, abs=1e-7)
        assert arm.in_collision(q, Scene([Sphere(c, r)])) == (expected <= 0.0)


def test_batched_queries_match_single_ones():
    arm = Robot.hoap3()
    rng = np.random.default_rng(4)
    qs = rng.uniform(arm.joint_limits[:, 0], arm.joint_limits[:, 1], size=(400, 4))
    scene = Scene([Box([0.15, -0.15, -0.05], [0.1, 0.1, 0.02])], forbidden=[Box([0.15, -0.15, 0.05], [0.1, 0.1, 0.1])])
    coll = arm.in_collision(qs, scene)
    dist = arm.distance(qs, scene)
    forb = arm.hand_in_forbidden(qs, scene)
    hands = arm.hand_position(qs)
    assert coll.shape == dist.shape == forb.shape == (400,) and hands.shape == (400, 3)
    assert coll.any() and not coll.all() and forb.any()
    for i, q in enumerate(qs):
        assert arm.in_collision(q, scene) == coll[i]
        assert arm.distance(q, scene) == dist[i]
        assert (dist[i] == 0) == coll[i]
        assert forb[i] == scene.in_forbidden(hands[i])
        inside = np.all(np.abs(hands[i] - [0.15, -0.15, 0.05]) <= 0.05)
        assert forb[i] == inside


def test_rollout_is_blocked_by_a_wall():
    arm = Robot.hoap3()
    # the straight arm swings down and out through a plate; only rolling out passes it
    wall = Box(center=[0.25, -0.111, -0.12], size=[0.1, 0.3, 0.01], name="wall")
    scene = Scene([wall])
    start, goal = np.array([0.0, -0.05, 0.0, -0.05]), np.array([1.4, -1.0, 0.0, -0.05])
    results = {}
    for contact in ["freeze", "slide"]:
        ds = reachrl.DynamicalSystem(robot=arm, contact=contact)
        traj = ds.rollout(start, goal, robot=arm, scene=scene)
        assert traj.blocked.any()
        assert not arm.in_collision(traj.positions, scene).any()
        free = ds.rollout(start, goal)
        assert arm.in_collision(free.positions, scene).any()  # without the scene it would pass through
        results[contact] = traj.final_position[0]
    assert results["freeze"] < 0.7  # stopped at first contact
    assert results["slide"] == pytest.approx(1.4, abs=0.05)  # rolled out, then got past


@pytest.mark.parametrize("contact", ["slide", "freeze"])
def test_blocked_rollout_matches_the_numpy_reference(contact):
    arm = Robot.hoap3()
    wall = Box(center=[0.25, -0.111, -0.12], size=[0.1, 0.3, 0.01], name="wall")
    scene = Scene([wall])
    ds = reachrl.DynamicalSystem(robot=arm, contact=contact)
    rng = np.random.default_rng(9)
    start, goal = np.array([0.0, -0.05, 0.0, -0.05]), np.array([1.4, -1.0, 0.3, -0.5])
    u = rng.normal(scale=0.3, size=(ds.n_samples, 4))
    traj = ds.rollout(start, goal, u, robot=arm, scene=scene)
    lim = arm.joint_limits
    pos, vel, blocked = ref.rollout(
        start,
        goal,
        u,
        ds.alpha,
        ds.beta,
        ds.dt,
        ds.duration,
        lim[:, 0],
        lim[:, 1],
        contact=contact,
        blocks=lambda q: arm.in_collision(q, scene),
    )
    assert blocked.any()
    np.testing.assert_array_equal(traj.blocked, blocked)
    np.testing.assert_allclose(traj.positions, pos, atol=1e-12)
    np.testing.assert_allclose(traj.velocities, vel, atol=1e-10)


#: A planar arm of three 10 cm links (capsules along x) about parallel z axes:
#: folding the elbows far enough lays link 3 across link 1.
_LINK = (
    '<link name="{name}"><collision><origin xyz="0.05 0 0" rpy="0 1.5707963 0"/>'
    '<geometry><capsule radius="0.01" length="0.08"/></geometry></collision></link>'
)
_JOINT = (
    '<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
    '<origin xyz="{x} 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
)
FOLDING_ARM = (
    '<robot name="fold"><link name="base"/>'
    + "".join(_LINK.format(name=f"l{i}") for i in (1, 2, 3))
    + _JOINT.format(name="j1", parent="base", child="l1", x=0)
    + _JOINT.format(name="j2", parent="l1", child="l2", x=0.1)
    + _JOINT.format(name="j3", parent="l2", child="l3", x=0.1)
    + "</robot>"
)


def test_self_collision_blocks_a_fold_onto_the_arm_and_skips_adjacent_links():
    free = Robot.from_urdf_string(FOLDING_ARM)
    guarded = Robot.from_urdf_string(FOLDING_ARM, self_collision=True)
    assert guarded.self_collision and not free.self_collision
    straight, folded = np.zeros(3), np.array([0.0, 2.6, 2.6])  # link 3 lies back across link 1
    # adjacent links meet at their joints and are not a collision
    assert not guarded.in_collision(straight, Scene())
    assert guarded.in_collision(folded, Scene()) and not free.in_collision(folded, Scene())
    ds = reachrl.DynamicalSystem(robot=guarded, contact="freeze")
    traj = ds.rollout(straight, folded, robot=guarded, scene=Scene())
    assert traj.blocked.any() and not guarded.in_collision(traj.positions, Scene()).any()
    assert not reachrl.DynamicalSystem(robot=free).rollout(straight, folded, robot=free, scene=Scene()).blocked.any()


def test_pairs_touching_at_the_start_are_left_untested():
    guarded = Robot.from_urdf_string(FOLDING_ARM, self_collision=True)
    folded = np.array([0.0, 2.6, 2.6])
    # a rollout that starts folded may unfold: the pair touching at the start is not a collision
    traj = reachrl.DynamicalSystem(robot=guarded).rollout(folded, np.zeros(3), robot=guarded, scene=Scene())
    assert traj.final_distance < 0.05


def test_a_learner_leaves_the_pairs_touching_at_its_start_untested():
    guarded = Robot.from_urdf_string(FOLDING_ARM, self_collision=True)
    ds = reachrl.DynamicalSystem(robot=guarded)
    basis = still_basis(ds)
    folded = np.array([0.0, 2.6, 2.6])
    task = reachrl.Task(basis, folded, np.zeros(3), ds, guarded, Scene())
    res = reachrl.learn(task, reachrl.NACConfig(max_trials=5), seed=0)
    assert res.success and res.trials == 1  # it unfolds at once, nothing blocks it
    # each rollout of a batch has its own start's exemptions (the last start is straight)
    _, blocked = ds.rollout_many(np.stack([folded, np.zeros(3)]), np.zeros(3), robot=guarded, scene=Scene())
    assert not blocked[0].any()
