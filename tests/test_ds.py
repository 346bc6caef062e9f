"""The modulated dynamical system (eq 8-14) against the NumPy reference and
analytic truths."""

import numpy as np
import pytest
import reference as ref

from reachrl import DynamicalSystem, gamma, joint_limit_factor


def random_case(rng, s):
    lim = np.sort(rng.uniform(-2.5, 2.5, size=(s, 2)), axis=1)
    lim[:, 1] += 0.2
    start = rng.uniform(lim[:, 0], lim[:, 1])
    goal = rng.uniform(lim[:, 0], lim[:, 1])
    return lim, start, goal


@pytest.mark.parametrize(("mode", "power"), [("ds", 2.0), ("modulation", 2.0), ("ds", 0.5), ("ds", 5.0)])
def test_rust_matches_numpy_reference(mode, power):
    rng = np.random.default_rng(1)
    for _ in range(25):
        s = int(rng.integers(1, 8))
        lim, start, goal = random_case(rng, s)
        dt = rng.choice([0.01, 0.02, 0.05])
        alpha = rng.uniform(2, min(30, 1 / dt))  # alpha * dt <= 1, the paper's per-step bound
        beta = alpha / rng.uniform(2, 6)
        T = rng.uniform(0.5, 3.0)
        ds = DynamicalSystem(alpha, beta, dt, T, lim, gamma_power=power)
        u = rng.normal(scale=2.0, size=(ds.n_samples, s))
        traj = ds.rollout(start, goal, u, mode=mode)
        pos, vel, blocked = ref.rollout(start, goal, u, alpha, beta, dt, T, lim[:, 0], lim[:, 1], mode=mode, gamma_power=power)
        assert traj.positions.shape == pos.shape == (ds.n_samples, s)
        np.testing.assert_allclose(traj.positions, pos, rtol=0, atol=1e-12)
        np.testing.assert_allclose(traj.velocities, vel, rtol=0, atol=1e-12 / dt)
        assert not traj.blocked.any() and not blocked.any()


def test_zero_modulation_converges_to_goal_from_many_starts():
    rng = np.random.default_rng(2)
    lim = np.tile([-3.0, 3.0], (4, 1))
    ds = DynamicalSystem(16.0, 4.0, 0.02, 4.0, lim)
    goal = np.array([0.3, -0.4, 0.8, -1.0])
    for _ in range(50):
        start = rng.uniform(-1.5, 1.5, size=4)
        traj = ds.rollout(start, goal)
        assert traj.final_distance < 1e-3 * max(1.0, np.linalg.norm(start - goal))
    # and the default 2 s movement gets within 2 cm-rad from a task-sized distance
    ds2 = DynamicalSystem(joint_limits=lim)
    assert ds2.rollout(goal + 0.5, goal).final_distance < 0.02


def test_gamma_endpoints_and_shape():
    assert gamma(0.0, 2.0) == 1.0
    assert gamma(2.0, 2.0) == 0.0
    ts = np.linspace(0, 2, 41)
    g = np.array([gamma(t, 2.0) for t in ts])
    assert np.all(np.diff(g) <= 0)
    np.testing.assert_allclose(g, ((2 - ts) / 2) ** 2, atol=1e-15)


def test_joint_limit_factor_values():
    assert joint_limit_factor(0.25, -1.0, 1.5) == pytest.approx(1.0, abs=1e-15)
    at_limit = joint_limit_factor(1.5, -1.0, 1.5)
    assert at_limit == pytest.approx(1 - np.arctanh(0.76) ** 10, abs=1e-12)
    assert 0.036 < at_limit < 0.038
    assert joint_limit_factor(1.6, -1.0, 1.5) == 0.0  # eq 13
    for q in np.linspace(-1.0, 1.5, 17):
        assert joint_limit_factor(q, -1.0, 1.5) == pytest.approx(ref.joint_limit_factor(q, -1.0, 1.5), abs=1e-14)


def test_positions_stay_inside_limits_under_strong_modulation():
    lim = np.array([[-1.0, 1.0], [-0.5, 0.2], [0.0, 2.0]])
    ds = DynamicalSystem(joint_limits=lim)
    u = np.tile([50.0, -50.0, 50.0], (ds.n_samples, 1))
    for mode in ("ds", "modulation"):
        traj = ds.rollout([0.0, 0.0, 1.0], [0.0, 0.0, 1.0], u, mode=mode)
        assert np.all(traj.positions >= lim[:, 0]) and np.all(traj.positions <= lim[:, 1])
    # a clamped joint comes back when the command reverses
    u2 = np.vstack([u[:50], -u[50:]])
    traj = ds.rollout([0.0, 0.0, 1.0], [0.0, 0.0, 1.0], u2, mode="modulation")
    assert traj.positions[49, 0] == pytest.approx(1.0) and traj.positions[-1, 0] < 0.5


def test_modulation_only_integrates_the_modulation_far_from_limits():
    rng = np.random.default_rng(3)
    lim = np.tile([-100.0, 100.0], (3, 1))
    ds = DynamicalSystem(joint_limits=lim)
    u = rng.normal(size=(ds.n_samples, 3))
    start = np.array([0.1, -0.2, 0.3])
    traj = ds.rollout(start, np.zeros(3), u, mode="modulation")
    expected = start + np.vstack([np.zeros(3), np.cumsum(u[:-1] * ds.dt, axis=0)])
    np.testing.assert_allclose(traj.positions, expected, atol=1e-9)


def test_bad_inputs_name_the_argument():
    ds = DynamicalSystem(joint_limits=np.tile([-1.0, 1.0], (2, 1)))
    n = ds.n_samples
    with pytest.raises(ValueError, match=r"start must have shape \(2,\)"):
        ds.rollout([0.0, 0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="goal"):
        ds.rollout([0.0, 0.0], [np.nan, 0.0])
    with pytest.raises(ValueError, match=r"modulation must have shape \(101, 2\)"):
        ds.rollout([0.0, 0.0], [0.0, 0.0], np.zeros((n - 1, 2)))
    with pytest.raises(ValueError, match="modulation"):
        ds.rollout([0.0, 0.0], [0.0, 0.0], [[np.inf, 0]] * n)
    with pytest.raises(ValueError, match="outside the joint limits"):
        ds.rollout([2.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="mode"):
        ds.rollout([0.0, 0.0], [0.0, 0.0], mode="fast")
    with pytest.raises(ValueError, match="dt"):
        DynamicalSystem(dt=0.0, dof=2)
    with pytest.raises(ValueError, match="joint_limits"):
        DynamicalSystem(joint_limits=[[1.0, 0.0]])
    with pytest.raises(ValueError, match="contact"):
        DynamicalSystem(dof=2, contact="bounce")


def test_rollout_many_matches_single_rollouts():
    from reachrl.paper import tasks

    task = tasks.box_task()
    ds, arm, scene = task.ds, task.robot, task.scene
    rng = np.random.default_rng(11)
    starts = np.array([tasks.box_task(start=s).start for s in tasks.box_starts(6)])
    mods = task.modulation()[None] + rng.normal(scale=0.2, size=(6, ds.n_samples, 4))
    pos, blocked = ds.rollout_many(starts, task.goal, mods, robot=arm, scene=scene)
    assert pos.shape == (6, ds.n_samples, 4) and blocked.shape == (6, ds.n_samples - 1)
    assert blocked.any()
    for i in range(6):
        one = ds.rollout(starts[i], task.goal, mods[i], robot=arm, scene=scene)
        np.testing.assert_array_equal(pos[i], one.positions)
        np.testing.assert_array_equal(blocked[i], one.blocked)
    shared, _ = ds.rollout_many(starts, np.tile(task.goal, (6, 1)), task.modulation(), mode="modulation")
    np.testing.assert_array_equal(shared[2], ds.rollout(starts[2], task.goal, task.modulation(), mode="modulation").positions)
    with pytest.raises(ValueError, match="starts"):
        ds.rollout_many(np.zeros((3, 5)), task.goal)
    with pytest.raises(ValueError, match="rollout 1"):
        bad = starts[:2].copy()
        bad[1, 0] = 10.0
        ds.rollout_many(bad, task.goal)


def test_the_gamma_family_hands_over_and_eq_11_is_its_quadratic():
    from reachrl import gamma

    for p in (0.25, 0.5, 1.0, 2.0, 5.0, 16.0):
        g = np.array([gamma(t, 2.0, p) for t in np.linspace(0, 2, 201)])
        assert g[0] == 1.0 and g[-1] == 0.0 and (np.diff(g) <= 0).all()
    for t in np.linspace(0, 2, 41):
        assert gamma(t, 2.0) == ref.gamma(t, 2.0) == ((2.0 - t) / 2.0) ** 2
    assert gamma(0.5, 2.0, 0.5) > gamma(0.5, 2.0) > gamma(0.5, 2.0, 5.0)  # smaller p: the modulation keeps control longer
    for bad in (0.0, -1.0, 100.0, float("nan")):
        with pytest.raises(ValueError, match="power must lie in"):
            gamma(1.0, 2.0, bad)
        with pytest.raises(ValueError, match="gamma_power must lie in"):
            DynamicalSystem(dof=2, gamma_power=bad)


# -- motion limits (beyond the paper) ---------------------------------------------
def test_motion_limits_ramp_the_velocity_at_the_acceleration_bound_up_to_the_speed_bound():
    """Unlimited joints (L = 1) and a modulation far beyond the bounds: the
    executed velocity is min(n a dt, v_max), exactly."""
    ds = DynamicalSystem(dt=0.02, duration=1.0, dof=2, velocity_limits=[0.5, np.inf], acceleration_limits=2.0)
    u = np.tile([10.0, -10.0], (ds.n_samples, 1))
    traj = ds.rollout(np.zeros(2), np.zeros(2), u, mode="modulation")
    n = np.arange(ds.n_samples)
    np.testing.assert_allclose(traj.velocities[:, 0], np.minimum(n * 2.0 * 0.02, 0.5), rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.velocities[:, 1], -n * 2.0 * 0.02, rtol=0, atol=1e-12)


def test_infinite_motion_limits_leave_the_papers_system_bit_identical():
    lim = np.array([[-2.0, 2.0]] * 3)
    rng = np.random.default_rng(4)
    plain = DynamicalSystem(joint_limits=lim)
    unbounded = DynamicalSystem(joint_limits=lim, velocity_limits=[np.inf] * 3, acceleration_limits=np.inf)
    u = rng.normal(0, 1.0, (plain.n_samples, 3))
    a = plain.rollout([0.1, -0.3, 0.5], [1.0, 0.2, -0.4], u)
    b = unbounded.rollout([0.1, -0.3, 0.5], [1.0, 0.2, -0.4], u)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.velocities, b.velocities)


def test_a_bounded_rollout_stays_within_its_bounds_and_settles_to_rest():
    lim = np.array([[-2.0, 2.0]] * 3)
    rng = np.random.default_rng(5)
    ds = DynamicalSystem(joint_limits=lim, velocity_limits=[0.8, 0.6, 1.0], acceleration_limits=[3.0, 2.0, 4.0])
    u = rng.normal(0, 1.5, (ds.n_samples, 3))
    traj = ds.settle(ds.rollout([0.1, -0.3, 0.5], [1.0, 0.2, -0.4], u))
    v = traj.velocities  # (x_new - x) / dt: the bounds to rounding
    assert np.all(np.abs(v) <= np.array([0.8, 0.6, 1.0]) * (1 + 1e-12))
    assert np.all(np.abs(np.diff(v, axis=0)) <= np.array([3.0, 2.0, 4.0]) * ds.dt + 1e-12)
    assert np.all(v[0] == 0) and np.abs(v[-1]).max() < 0.005 and len(traj.times) > ds.n_samples
    np.testing.assert_allclose(np.diff(traj.times), ds.dt)


def test_bad_motion_limits_are_refused():
    for kw in (
        {"velocity_limits": [1.0, 0.0]},
        {"acceleration_limits": -1.0},
        {"velocity_limits": [1.0]},
        {"acceleration_limits": np.nan},
    ):
        with pytest.raises(ValueError, match="must be one positive number or 2"):
            DynamicalSystem(dof=2, **kw)
