"""A numba peer of reachrl's trial: what a strong Python user would write in
an afternoon to score many learners' noisy commands on a URDF arm in a box
scene, compiled with ``@njit``, for benches/compare.py.

It reads the arm from the URDF itself (benches/peer_arm.py) and the boxes
from the task's scene, and scores a batch of means ``theta`` the
way a NAC trial scores its command (eq 16): the modulation of ``theta``
(eq 5) rolled out alone (eq 12, the joint-limit factor of eq 13-14, clamped
to the limits), every step's candidate tested against the boxes (the
capsule's core segment against each box in closed form) and, when blocked,
the `slide` contact (the largest subset of joints that can move, farthest
move first), then ``R = -c1 sum |cmd - m1| - c2 |x_N - goal|``. The batch
advances in lockstep: step ``n`` of every rollout before step ``n + 1``.

Nothing here calls reachrl's core; ``tests/test_peers.py`` checks that both
give the same rewards.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit
from peer_arm import PeerTask

numba_version = numba.__version__


@njit(cache=True)
def _rotate_into(out, r, axis, q):
    """out = r @ Rot(axis, q) (Rodrigues), without temporaries."""
    c, s = np.cos(q), np.sin(q)
    x, y, z = axis[0], axis[1], axis[2]
    t = 1.0 - c
    m00, m01, m02 = c + x * x * t, x * y * t - z * s, x * z * t + y * s
    m10, m11, m12 = y * x * t + z * s, c + y * y * t, y * z * t - x * s
    m20, m21, m22 = z * x * t - y * s, z * y * t + x * s, c + z * z * t
    for i in range(3):
        a, b, d = r[i, 0], r[i, 1], r[i, 2]
        out[i, 0] = a * m00 + b * m10 + d * m20
        out[i, 1] = a * m01 + b * m11 + d * m21
        out[i, 2] = a * m02 + b * m12 + d * m22


@njit(cache=True)
def _segment_box_sq(a, b, h, cuts):
    """Squared distance from segment a-b to the box [-h, h] (box frame): the
    point a + t (b - a) crosses at most six face planes, between which the
    squared distance is one quadratic; the least piece minimum wins."""
    cuts[0] = 0.0
    n = 1
    for i in range(3):
        di = b[i] - a[i]
        if di != 0.0:
            for bound in (-h[i], h[i]):
                t = (bound - a[i]) / di
                if 0.0 < t < 1.0:
                    cuts[n] = t
                    n += 1
    cuts[n] = 1.0
    n += 1
    for i in range(1, n):  # insertion sort of at most 8 cuts
        v = cuts[i]
        j = i - 1
        while j >= 0 and cuts[j] > v:
            cuts[j + 1] = cuts[j]
            j -= 1
        cuts[j + 1] = v
    best = np.inf
    for w in range(-1, n - 1):
        if w < 0:
            ts = (0.0, 1.0)
        else:
            t0, t1 = cuts[w], cuts[w + 1]
            if t1 <= t0:
                continue
            mid = 0.5 * (t0 + t1)
            qa = 0.0
            qb = 0.0
            for i in range(3):
                di = b[i] - a[i]
                p = a[i] + mid * di
                if p > h[i]:
                    bound = h[i]
                elif p < -h[i]:
                    bound = -h[i]
                else:
                    continue
                qa += di * di
                qb += di * (a[i] - bound)
            if qa <= 0.0:
                continue
            t = min(max(-qb / qa, t0), t1)
            ts = (t, t)
        for t in ts:
            acc = 0.0
            for i in range(3):
                out = max(abs(a[i] + t * (b[i] - a[i])) - h[i], 0.0)
                acc += out * out
            best = min(best, acc)
    return best


@njit(cache=True)
def _blocked(q, arm, boxes, work):
    """Whether the arm at q touches a box: forward kinematics, then each
    capsule against each box (world boxes first, then the closed form)."""
    op, orr, ax, qi, sl, sa, sb, sr = arm
    rt, bc, bh, blo, bhi = boxes
    rots, pos, tmp, pa, pb, la, lb, cuts = work
    nj = op.shape[0]
    for j in range(nj):
        for i in range(3):
            pos[j + 1, i] = pos[j, i] + rots[j, i, 0] * op[j, 0] + rots[j, i, 1] * op[j, 1] + rots[j, i, 2] * op[j, 2]
            for k in range(3):
                tmp[i, k] = rots[j, i, 0] * orr[j, 0, k] + rots[j, i, 1] * orr[j, 1, k] + rots[j, i, 2] * orr[j, 2, k]
        if qi[j] >= 0:
            _rotate_into(rots[j + 1], tmp, ax[j], q[qi[j]])
        else:
            rots[j + 1] = tmp
    for s in range(sl.shape[0]):
        k = sl[s]
        rad = sr[s]
        for i in range(3):
            pa[i] = pos[k, i] + rots[k, i, 0] * sa[s, 0] + rots[k, i, 1] * sa[s, 1] + rots[k, i, 2] * sa[s, 2]
            pb[i] = pos[k, i] + rots[k, i, 0] * sb[s, 0] + rots[k, i, 1] * sb[s, 1] + rots[k, i, 2] * sb[s, 2]
        for o in range(bc.shape[0]):
            apart = False
            for i in range(3):
                if min(pa[i], pb[i]) - rad > bhi[o, i] or max(pa[i], pb[i]) + rad < blo[o, i]:
                    apart = True
                    break
            if apart:
                continue
            for i in range(3):
                la[i] = 0.0
                lb[i] = 0.0
                for k2 in range(3):
                    la[i] += rt[o, i, k2] * (pa[k2] - bc[o, k2])
                    lb[i] += rt[o, i, k2] * (pb[k2] - bc[o, k2])
            if _segment_box_sq(la, lb, bh[o], cuts) <= rad * rad:
                return True
    return False


@njit(cache=True)
def score_lockstep(cmds, m1, start, goal, dt, qmin, qmax, c1, c2, subsets, group, arm, boxes):
    """Rewards of the commands ``cmds`` (P, N, s), all advanced step by step
    together: each rollout's state lives in a (P, s) array. ``subsets`` are
    the slide's joint subsets ordered by size, largest first; group ``g``
    holds rows ``group[g]:group[g + 1]``."""
    P, N, s = cmds.shape
    nj = arm[0].shape[0]
    rots = np.empty((nj + 1, 3, 3))
    pos = np.zeros((nj + 1, 3))
    rots[0] = np.eye(3)
    work = (rots, pos, np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(8))
    xs = np.empty((P, s))
    for p in range(P):
        xs[p] = start
    mean = 0.5 * (qmin + qmax)
    span = qmax - qmin
    cand = np.empty(s)
    trial = np.empty(s)
    lengths = np.empty(subsets.shape[0])
    order = np.empty(subsets.shape[0], dtype=np.int64)
    for n in range(N - 1):
        for p in range(P):
            same = True
            for i in range(s):
                x = xs[p, i]
                lf = 1.0 - abs(np.arctanh(1.52 * (x - mean[i]) / span[i])) ** 10
                cand[i] = min(max(x + lf * cmds[p, n, i] * dt, qmin[i]), qmax[i])
                same = same and cand[i] == x
            if same or not _blocked(cand, arm, boxes, work):
                xs[p] = cand
                continue
            # slide: subsets by size, largest first; in a size, the farthest move first
            moved = False
            for g in range(group.shape[0] - 1):
                lo, hi = group[g], group[g + 1]
                for m in range(lo, hi):
                    acc = 0.0
                    for i in range(s):
                        if subsets[m, i]:
                            acc += (cand[i] - xs[p, i]) ** 2
                    lengths[m] = acc
                    # stable insertion by decreasing length
                    j = m - 1
                    while j >= lo and lengths[order[j]] < acc:
                        order[j + 1] = order[j]
                        j -= 1
                    order[j + 1] = m
                for r in range(lo, hi):
                    m = order[r]
                    if lengths[m] <= 0.0:
                        continue
                    for i in range(s):
                        trial[i] = cand[i] if subsets[m, i] else xs[p, i]
                    if not _blocked(trial, arm, boxes, work):
                        xs[p] = trial
                        moved = True
                        break
                if moved:
                    break
    rewards = np.empty(P)
    for p in range(P):
        sim = 0.0
        for n in range(N - 1):
            acc = 0.0
            for i in range(s):
                acc += (cmds[p, n, i] - m1[n, i]) ** 2
            sim += np.sqrt(acc)
        acc = 0.0
        for i in range(s):
            acc += (xs[p, i] - goal[i]) ** 2
        rewards[p] = -c1 * sim - c2 * np.sqrt(acc)
    return rewards


class NumbaPeer(PeerTask):
    """The compiled peer: ``score(thetas)`` gives each set of means' reward."""

    def score_commands(self, cmds: np.ndarray) -> np.ndarray:
        """The reward of each command (P, N, s)."""
        a, b = self.arm, self.boxes
        arm = (a.origin_p, a.origin_r, a.axis, a.q_index, a.shape_link, a.shape_a, a.shape_b, a.shape_r)
        boxes = (b.rt, b.center, b.half, b.lo, b.hi)
        return score_lockstep(
            np.ascontiguousarray(cmds), self.m1, self.start, self.goal, self.dt, self.qmin, self.qmax, self.c1, self.c2,
            self.subsets, self.group, arm, boxes,
        )  # fmt: skip


@njit(cache=True)
def rollout_lockstep_free(starts, goal, u, alpha, beta, dt, T, qmin, qmax):
    """The dynamical system's rollout (eq 8-14) in free space for every
    start of ``starts`` (M, s), all advanced step by step together: the
    positions and velocities (M, N, s), as the core returns them."""
    M, s = starts.shape
    N = u.shape[0]
    pos = np.empty((M, N, s))
    vel = np.zeros((M, N, s))
    pos[:, 0] = starts
    mean = 0.5 * (qmin + qmax)
    span = qmax - qmin
    for n in range(N - 1):
        r = (T - n * dt) / T
        g = r * r
        for m in range(M):
            for i in range(s):
                x = pos[m, n, i]
                v = vel[m, n, i] + alpha * (-vel[m, n, i] + beta * (goal[i] - x)) * dt
                vd = (1.0 - g) * v + g * u[n, i]
                lf = 1.0 - abs(np.arctanh(1.52 * (x - mean[i]) / span[i])) ** 10
                c = min(max(x + lf * vd * dt, qmin[i]), qmax[i])
                vel[m, n + 1, i] = (c - x) / dt
                pos[m, n + 1, i] = c
    return pos, vel
