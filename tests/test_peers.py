"""The peers of benches/compare.py compute what the core computes: their own
forward kinematics from the URDF, capsule-box distance and slide contact
(compiled with numba, or vectorised with NumPy) give the core's trial
rewards on noisy means of the box task, so the benchmark compares equal
work; the numba free rollout gives the NumPy reference's."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reachrl import NACConfig
from reachrl._defaults import DEFAULTS
from reachrl.paper import tasks

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benches"))

import numba_peer  # noqa: E402
import numpy_peer  # noqa: E402
import peer_arm  # noqa: E402
import reference as ref  # noqa: E402


@pytest.fixture(scope="module")
def box():
    return tasks.box_task()


def noisy_means(task, count, seed, scale=1.0):
    b = task.basis
    mu, cov = np.asarray(b.mu), np.asarray(b.component_cov)
    chol = np.linalg.cholesky(0.5 * (cov + np.transpose(cov, (0, 2, 1))))
    z = np.random.default_rng(seed).normal(size=(count, *mu.shape))
    return np.ascontiguousarray(mu[None] + scale * np.einsum("kij,pkj->pki", chol, z))


@pytest.mark.parametrize("peer_class", [numba_peer.NumbaPeer, numpy_peer.NumpyPeer])
@pytest.mark.parametrize("scale", [1.0, 3.0])
def test_the_peers_score_trials_as_the_core(box, scale, peer_class):
    cfg = NACConfig(sigma_min=0.0, ds_weight=0.0, clearance=None, c4=0.0)
    thetas = noisy_means(box, 24, seed=5, scale=scale)
    core = np.asarray(box._core(cfg).score_many(cfg._core(), thetas))
    c1, c2, _ = DEFAULTS["reward"]["reach"]
    peer = peer_class(box, ROOT / "urdf" / "hoap3_right_arm.urdf", "chest", "hand", c1, c2)
    np.testing.assert_allclose(peer.score(thetas), core, rtol=0, atol=1e-9)
    # most commands are blocked by the plate: the slide contact is exercised
    blocked = [
        box.ds.rollout(box.start, box.goal, box.modulation(t), mode="modulation", robot=box.robot, scene=box.scene).blocked.sum()
        for t in thetas
    ]
    assert sum(b > 10 for b in blocked) >= len(blocked) // 2


def test_the_peers_read_the_arm_as_the_core(box):
    arm = peer_arm.arm_from_urdf(ROOT / "urdf" / "hoap3_right_arm.urdf", "chest", "hand")
    assert list(arm.q_index) == [0, 1, 2, 3, -1] and len(arm.shape_r) == 2
    # the capsules' end points, placed by the peer's own kinematics, lie on the core's links
    q = np.array([0.3, -0.4, 0.2, -1.0])
    poses = box.robot.link_poses(q)
    rots, pos = [np.eye(3)], [np.zeros(3)]
    for j in range(len(arm.q_index)):
        r = rots[-1] @ arm.origin_r[j]
        if arm.q_index[j] >= 0:
            a = arm.axis[j]
            kx = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            t = q[arm.q_index[j]]
            r = r @ (np.eye(3) + np.sin(t) * kx + (1 - np.cos(t)) * kx @ kx)
        pos.append(pos[-1] + rots[-1] @ arm.origin_p[j])
        rots.append(r)
    for k in range(len(rots)):
        np.testing.assert_allclose(rots[k], poses[k][:3, :3], atol=1e-12)
        np.testing.assert_allclose(pos[k], poses[k][:3, 3], atol=1e-12)


def test_the_peer_rolls_out_free_space_as_the_reference(box):
    ds = box.ds
    lim = np.asarray(ds.joint_limits)
    u = box.modulation()
    starts = box.start[None] + np.random.default_rng(2).normal(scale=1e-3, size=(5, 4))
    pos, vel = numba_peer.rollout_lockstep_free(
        starts, box.goal, u, ds.alpha, ds.beta, ds.dt, ds.duration, lim[:, 0].copy(), lim[:, 1].copy()
    )
    for m in range(len(starts)):
        p, v, _ = ref.rollout(starts[m], box.goal, u, ds.alpha, ds.beta, ds.dt, ds.duration, lim[:, 0], lim[:, 1])
        np.testing.assert_allclose(pos[m], p, atol=1e-12)
        np.testing.assert_allclose(vel[m], v, atol=1e-9)


@pytest.mark.parametrize("script", ["compare.py", "commands.py", "clear_path.py", "cpu_kernels.py"])
def test_the_benchmark_scripts_start(script):
    # their imports at least: a module moved under them once went unnoticed
    out = subprocess.run([sys.executable, str(ROOT / "benches" / script), "--help"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "usage" in out.stdout
