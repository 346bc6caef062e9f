"""A NumPy peer of reachrl's trial, for benches/compare.py: the numba peer's
work (benches/numba_peer.py) written the way a NumPy user vectorises it.

Every array operation acts on the whole batch: each step computes all
candidates at once, tests them in one vectorised collision query (forward
kinematics by stacked rotation matrices, each capsule's core segment
against each box with the closed-form distance over the batch), and for
the blocked rollouts tests every subset of the slide contact at once, then
takes each rollout's first free subset in the slide's order (size, then
the farthest move, then enumeration order). Nothing here calls reachrl's
core; tests/test_peers.py checks it gives the core's rewards.
"""

from __future__ import annotations

import numpy as np
from peer_arm import PeerTask


def _rotations(axis: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotations by each of ``q`` (M,) about the unit ``axis``: (M, 3, 3) (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    return c * np.eye(3) + s * k + (1.0 - c) * np.outer(axis, axis)


def _segment_box_sq(a: np.ndarray, b: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Squared distances from the segments a-b (M, 3) to the box [-h, h]: the
    least of the convex piecewise quadratic's piece minima, for the batch."""
    d = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        planes = np.concatenate([(-h - a) / d, (h - a) / d], axis=1)
    moving = d != 0.0
    inside = np.concatenate([moving, moving], axis=1) & (planes > 0.0) & (planes < 1.0)
    m = len(a)
    cuts = np.concatenate([np.zeros((m, 1)), np.where(inside, planes, 0.0), np.ones((m, 1))], axis=1)
    cuts.sort(axis=1)
    t0, t1 = cuts[:, :-1], cuts[:, 1:]
    mid = 0.5 * (t0 + t1)
    p = a[:, None, :] + mid[..., None] * d[:, None, :]
    bound = np.where(p > h, h, np.where(p < -h, -h, np.nan))
    out = ~np.isnan(bound)
    qa = np.where(out, d[:, None, :] ** 2, 0.0).sum(axis=2)
    qb = np.where(out, d[:, None, :] * (a[:, None, :] - np.nan_to_num(bound)), 0.0).sum(axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(-qb / qa, t0, t1)
    t = np.where((t1 > t0) & (qa > 0.0), t, 0.0)
    ts = np.concatenate([np.zeros((m, 1)), np.ones((m, 1)), t], axis=1)
    pts = a[:, None, :] + ts[..., None] * d[:, None, :]
    return (np.maximum(np.abs(pts) - h, 0.0) ** 2).sum(axis=2).min(axis=1)


class NumpyPeer(PeerTask):
    """The vectorised peer: ``score(thetas)`` gives each set of means' reward."""

    def blocked(self, qs: np.ndarray) -> np.ndarray:
        """Whether the arm at each configuration of ``qs`` (M, s) touches a box."""
        a, bx = self.arm, self.boxes
        m = len(qs)
        rots, pos = [np.broadcast_to(np.eye(3), (m, 3, 3))], [np.zeros((m, 3))]
        for j in range(len(a.q_index)):
            pos.append(pos[-1] + rots[-1] @ a.origin_p[j])
            r = rots[-1] @ a.origin_r[j]
            if a.q_index[j] >= 0:
                r = r @ _rotations(a.axis[j], qs[:, a.q_index[j]])
            rots.append(r)
        hit = np.zeros(m, dtype=bool)
        for s, k in enumerate(a.shape_link):
            pa = pos[k] + rots[k] @ a.shape_a[s]
            pb = pos[k] + rots[k] @ a.shape_b[s]
            rad = a.shape_r[s]
            lo, hi = np.minimum(pa, pb) - rad, np.maximum(pa, pb) + rad
            for o in range(len(bx.center)):
                near = ~hit & np.all((lo <= bx.hi[o]) & (hi >= bx.lo[o]), axis=1)
                if near.any():
                    la = (pa[near] - bx.center[o]) @ bx.rt[o].T
                    lb = (pb[near] - bx.center[o]) @ bx.rt[o].T
                    hit[np.flatnonzero(near)] = _segment_box_sq(la, lb, bx.half[o]) <= rad * rad
        return hit

    def score_commands(self, cmds: np.ndarray) -> np.ndarray:
        """The reward of each command (P, N, s), all rolled out in lockstep."""
        p_count, n_steps, s = cmds.shape
        xs = np.tile(self.start, (p_count, 1))
        mean, span = 0.5 * (self.qmin + self.qmax), self.qmax - self.qmin
        subsets = self.subsets
        size = subsets.sum(axis=1)
        enumeration = np.arange(len(subsets))
        for n in range(n_steps - 1):
            lf = 1.0 - np.abs(np.arctanh(1.52 * (xs - mean) / span)) ** 10
            cand = np.clip(xs + lf * cmds[:, n] * self.dt, self.qmin, self.qmax)
            moved = np.flatnonzero(np.any(cand != xs, axis=1))
            blocked = np.zeros(p_count, dtype=bool)
            blocked[moved] = self.blocked(cand[moved])
            free = ~blocked
            xs[free] = cand[free]
            b = np.flatnonzero(blocked)
            if b.size == 0:
                continue
            # every subset of every blocked rollout at once, then each one's first free in the slide's order
            trials = np.where(subsets[None], cand[b][:, None, :], xs[b][:, None, :])
            lengths = np.where(subsets[None], (cand[b] - xs[b])[:, None, :] ** 2, 0.0).sum(axis=2)
            ok = (lengths > 0.0) & ~self.blocked(trials.reshape(-1, s)).reshape(len(b), -1)
            order = np.lexsort((np.broadcast_to(enumeration, lengths.shape), -lengths, np.broadcast_to(-size, lengths.shape)))
            ranked = np.take_along_axis(ok, order, axis=1)
            found = ranked.any(axis=1)
            pick = order[np.arange(len(b)), ranked.argmax(axis=1)]
            xs[b[found]] = trials[found, pick[found]]
        return self.rewards(cmds, xs)
