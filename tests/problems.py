"""Test problems shared by several test files."""

import numpy as np

from reachrl import GMR, Box, Demonstrations, DynamicalSystem, ModulationBasis, Robot, Scene, Task


def blocked_reach_task(plate_at: float = 0.4) -> Task:
    """The HOAP-3 arm reaching between two joint configurations along
    bell-shaped demonstrations, with a thin plate across the unlearned hand
    path at ``plate_at`` of its arc length."""
    arm = Robot.hoap3()
    rng = np.random.default_rng(0)
    qs = np.array([0.9, -0.3, 0.0, -0.6])
    qg = np.array([0.5, -0.6, 0.3, -1.3])
    demos = []
    for _ in range(10):
        n = int(rng.integers(90, 110))
        tau = np.linspace(0, 1, n)
        mj = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        s0 = qs + rng.normal(scale=0.03, size=4)
        g = qg + rng.normal(scale=0.03, size=4)
        bump = np.sin(np.pi * tau)[:, None] * np.array([-0.3, 0.1, 0.0, 0.2]) * (1 + 0.2 * rng.normal())
        demos.append(s0 + np.outer(mj, g - s0) + bump)
    D = Demonstrations(demos, 0.02)
    model = GMR(6).fit(D)
    ds = DynamicalSystem(robot=arm, duration=D.mean_duration)
    basis = model.modulation_basis(ds.times)
    free = ds.rollout(qs, qg, basis.modulation())
    hand = arm.hand_position(free.positions)
    arc = np.r_[0, np.cumsum(np.linalg.norm(np.diff(hand, axis=0), axis=1))]
    i = int(np.searchsorted(arc, plate_at * arc[-1]))
    d = hand[i + 1] - hand[i - 1]
    plate = Box(hand[i], [0.01, 0.06, 0.02], rpy=[0, 0, np.arctan2(d[1], d[0])], name="plate")
    return Task(basis, qs, qg, ds, arm, Scene([plate]), name="blocked reach")


def make_demos(rng, n=8, s=3):
    """Bell-shaped reaching in joint space with variation in amplitude and duration."""
    demos = []
    for _ in range(n):
        steps = int(rng.integers(80, 120))
        tau = np.linspace(0, 1, steps)
        shape = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        start = rng.normal(scale=0.05, size=s)
        goal = np.array([0.8, -0.5, 0.3])[:s] + rng.normal(scale=0.05, size=s)
        bump = np.sin(np.pi * tau)[:, None] * np.array([0.3, 0.2, -0.1])[:s]
        demos.append(start + np.outer(shape, goal - start) + bump)
    return Demonstrations(demos, dt=0.02)


def still_basis(ds: DynamicalSystem, variance: float = 0.01) -> ModulationBasis:
    """One GMM component and no modulation for ``ds``: a task whose unlearned
    movement is the attractor's alone."""
    n, s = ds.n_samples, ds.dof
    cov = np.eye(s) * variance
    return ModulationBasis(ds.times, np.ones((n, 1)), np.zeros((n, 1, s)), np.tile(cov, (n, 1, 1)), np.zeros((1, s)), cov[None])
