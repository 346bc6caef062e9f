"""Plain NumPy implementations of the paper's equations, written for clarity,
not speed: the independent truth the Rust core is tested against.

Nothing here imports reachrl.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def gamma(t: float, T: float, p: float = 2.0) -> float:
    """eq 11 (p = 2) and its family ((T - t)/T)^p, clamped to [0, T]."""
    r = min(max((T - t) / T, 0.0), 1.0)
    return r * r if p == 2.0 else r**p


def joint_limit_factor(q: float, qmin: float, qmax: float) -> float:
    """eq 13-14."""
    if not (np.isfinite(qmin) and np.isfinite(qmax)):
        return 1.0 if qmin <= q <= qmax else 0.0
    if q < qmin or q > qmax:
        return 0.0
    x = 1.52 * (q - (qmin + qmax) / 2) / (qmax - qmin)
    return 1.0 - abs(np.arctanh(x)) ** 10


def rollout(
    start,
    goal,
    modulation,
    alpha: float,
    beta: float,
    dt: float,
    T: float,
    qmin,
    qmax,
    mode: str = "ds",
    contact: str = "slide",
    blocks: Callable[[np.ndarray], bool] | None = None,
    gamma_power: float = 2.0,
):
    """The rollout of eq 8-14 as docs/design.md states it, one step at a time.
    Returns (positions, velocities, blocked)."""
    s = len(start)
    N = int(round(T / dt)) + 1
    xs = np.array(start, dtype=float)
    vs = np.zeros(s)
    goal = np.asarray(goal, dtype=float)
    positions = [xs.copy()]
    velocities = [vs.copy()]
    blocked_steps = []
    for n in range(N - 1):
        t = n * dt
        u = modulation[n]
        if mode == "ds":
            acc = alpha * (-vs + beta * (goal - xs))  # eq 8
            v = vs + acc * dt  # eq 9
            g = gamma(t, T, gamma_power)
            vd = (1 - g) * v + g * u  # eq 10
        else:
            vd = np.array(u, dtype=float)
        L = np.array([joint_limit_factor(xs[i], qmin[i], qmax[i]) for i in range(s)])
        cand = np.clip(xs + L * vd * dt, qmin, qmax)  # eq 12, clamped
        blocked = bool(blocks is not None and not np.array_equal(cand, xs) and blocks(cand))
        if blocked:
            new = None
            if contact == "slide":
                new = _slide(xs, cand, blocks)
            if new is None:
                vs = np.zeros(s)
            else:
                vs = (new - xs) / dt
                xs = new
        else:
            vs = (cand - xs) / dt
            xs = cand
        positions.append(xs.copy())
        velocities.append(vs.copy())
        blocked_steps.append(blocked)
    return np.array(positions), np.array(velocities), np.array(blocked_steps, dtype=bool)


def _slide(xs, cand, blocks):
    """Largest collision-free proper subset of joints; ties: farthest move."""
    s = len(xs)
    for size in range(s - 1, 0, -1):
        options = []
        for mask in range(1, 2**s - 1):
            if bin(mask).count("1") != size:
                continue
            moving = np.array([(mask >> i) & 1 == 1 for i in range(s)])
            trial = np.where(moving, cand, xs)
            length = float(np.sum((trial - xs) ** 2))
            if length > 0:
                options.append((length, mask, trial))
        # farthest first, enumeration order among equals (stable sort)
        options.sort(key=lambda o: -o[0])
        for _, _, trial in options:
            if not blocks(trial):
                return trial
    return None


def modulation(h, c, theta):
    """m[n] = sum_k h[n,k] (theta_k + c[n,k]) (eq 5 in the means)."""
    return np.einsum("nk,nks->ns", h, theta[None, :, :] + c)


def nac_trial(
    h,
    c,
    sigma,
    component_cov,
    theta,
    normals,
    start,
    goal,
    ds_args: dict,
    exploration: str = "episode",
    sigma_scale: float = 1.0,
    sigma_min: float = 0.0,
    gamma_d: float = 1.0,
    weights=(1.0, 100.0, 0.0),
    contact_weight: float = 0.0,
    reward: str = "reach",
    blocks=None,
    in_forbidden=None,
):
    """One noisy trial of the learner (eq 15, 16/33, 23-25) with given standard normals, with
    the demonstrated means as trial 1's modulation. Returns (command, R, phis)."""
    N, K = h.shape
    s = theta.shape[1]
    m = modulation(h, c, theta)
    m1 = m  # the means have not moved yet
    z = np.asarray(normals, dtype=float)
    if exploration == "episode":
        eps = np.empty((K, s))
        expl = [sigma_scale**2 * component_cov[k] + sigma_min**2 * np.eye(s) for k in range(K)]
        for k in range(K):
            eps[k] = np.linalg.cholesky(expl[k]) @ z[k * s : (k + 1) * s]
        cmd = m + h @ eps
        phis = []
        for k in range(K):
            S_expl = expl[k]
            phis.append(np.concatenate([[1.0], np.linalg.solve(S_expl, eps[k])]))
    else:
        eps = np.empty((N, s))
        score = np.empty((N, s))
        for n in range(N):
            expl = sigma_scale**2 * sigma[n] + sigma_min**2 * np.eye(s)
            eps[n] = np.linalg.cholesky(expl) @ z[n * s : (n + 1) * s]
            score[n] = np.linalg.solve(expl, eps[n])
        cmd = m + eps
        phis = []
        for k in range(K):
            phi = np.zeros(1 + s)
            for n in range(N - 1):
                phi += gamma_d**n * np.concatenate([[1.0], h[n, k] * score[n]])
            phis.append(phi)
    pos, _, blocked = rollout(start, goal, cmd, mode="modulation", blocks=blocks, **ds_args)
    similarity = sum(np.linalg.norm(cmd[n] - m1[n]) for n in range(N - 1))
    dist = np.linalg.norm(pos[-1] - goal)
    c1, c2, c3 = weights
    if reward == "reach":
        R = -c1 * similarity - c2 * dist
    else:
        inside = sum(bool(in_forbidden(q)) for q in pos)
        R = -c1 * similarity - c2 * inside - c3 * dist
    R -= contact_weight * np.count_nonzero(blocked)  # the contact term, beyond the paper
    return cmd, R, phis
