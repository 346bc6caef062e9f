"""GMM by EM and GMR (eq 1-7) against analytic truth and the independent
``gmr`` package."""

import gmr as gmr_pkg
import numpy as np
import pytest
from problems import make_demos

from reachrl import GMR, DynamicalSystem


def random_gmm(rng, K, s):
    d = 1 + s
    priors = rng.dirichlet(np.ones(K))
    means = np.column_stack([np.sort(rng.uniform(0, 2, K)), rng.normal(size=(K, s))])
    covs = []
    for _ in range(K):
        A = rng.normal(size=(d, d)) * 0.3
        covs.append(A @ A.T + 0.05 * np.eye(d))
    return priors, means, np.array(covs)


def test_single_gaussian_is_linear_regression():
    mean = np.array([1.0, 0.5, -0.2])
    cov = np.array([[0.4, 0.1, -0.05], [0.1, 0.3, 0.02], [-0.05, 0.02, 0.2]])
    model = GMR.from_parameters([1.0], [mean], [cov])
    t = np.linspace(-1, 3, 9)
    m, S = model.predict(t)
    slope = cov[1:, 0] / cov[0, 0]
    np.testing.assert_allclose(m, mean[1:] + np.outer(t - mean[0], slope), atol=1e-13)
    cond = cov[1:, 1:] - np.outer(cov[1:, 0], cov[0, 1:]) / cov[0, 0]
    np.testing.assert_allclose(S, np.broadcast_to(cond, (9, 2, 2)), atol=1e-13)
    # exact and paper forms agree for one component
    np.testing.assert_allclose(model.predict(t, covariance="exact")[1], S, atol=1e-13)


def test_two_separated_components_switch_at_the_midpoint():
    covs = np.array([np.diag([0.01, 0.01]), np.diag([0.01, 0.01])])
    model = GMR.from_parameters([0.5, 0.5], [[0.0, -1.0], [2.0, 3.0]], covs)
    m, _ = model.predict([0.2, 0.9, 1.0, 1.1, 1.8])
    assert m[0, 0] == pytest.approx(-1.0, abs=1e-6) and m[-1, 0] == pytest.approx(3.0, abs=1e-6)
    assert m[2, 0] == pytest.approx(1.0, abs=1e-12)  # equal weights at the midpoint
    h = model.responsibilities([1.0])
    np.testing.assert_allclose(h, [[0.5, 0.5]], atol=1e-12)


def test_far_times_give_finite_weights():
    covs = np.array([np.diag([0.001, 0.01]), np.diag([0.001, 0.01])])
    model = GMR.from_parameters([0.5, 0.5], [[0.0, -1.0], [1.0, 3.0]], covs)
    h = model.responsibilities([-1e3, 1e3, 0.5])
    assert np.all(np.isfinite(h)) and np.allclose(h.sum(axis=1), 1.0)
    np.testing.assert_allclose(h[0], [1, 0], atol=1e-12)
    np.testing.assert_allclose(h[1], [0, 1], atol=1e-12)
    assert np.all(np.isfinite(model.predict([-1e3, 1e3])[0]))


@pytest.mark.parametrize("seed", range(12))
def test_matches_the_gmr_package(seed):
    rng = np.random.default_rng(seed)
    K, s = int(rng.integers(2, 11)), int(rng.integers(1, 8))
    priors, means, covs = random_gmm(rng, K, s)
    ours = GMR.from_parameters(priors, means, covs)
    theirs = gmr_pkg.GMM(n_components=K, priors=priors, means=means, covariances=covs)
    t = np.linspace(-0.2, 2.2, 15)
    m, _ = ours.predict(t)
    _, exact = ours.predict(t, covariance="exact")
    np.testing.assert_allclose(m, theirs.predict(np.array([0]), t[:, None]), atol=1e-9)
    for n, tn in enumerate(t):
        cond = theirs.condition(np.array([0]), np.array([tn]))
        np.testing.assert_allclose(cond.priors, ours.responsibilities([tn])[0], atol=1e-9)
        mvn = cond.to_mvn()
        np.testing.assert_allclose(mvn.mean, m[n], atol=1e-9)
        np.testing.assert_allclose(mvn.covariance, exact[n], atol=1e-9)
        # eq 7 squares the weights of the same conditional covariances
        paper = np.einsum("k,kij->ij", cond.priors**2, cond.covariances)
        np.testing.assert_allclose(ours.predict([tn])[1][0], paper, atol=1e-9)
    # log density (eq 1-2) against gmr's
    X = np.column_stack([t, rng.normal(size=(15, s))])
    np.testing.assert_allclose(np.exp(ours.log_likelihood(X)), theirs.to_probability_density(X), rtol=1e-9)


def test_modulation_basis_reproduces_eq5():
    rng = np.random.default_rng(7)
    priors, means, covs = random_gmm(rng, 5, 3)
    model = GMR.from_parameters(priors, means, covs)
    t = np.linspace(0, 2, 41)
    basis = model.modulation_basis(t)
    assert basis.h.shape == (41, 5) and basis.c.shape == (41, 5, 3)
    assert basis.sigma.shape == (41, 3, 3) and basis.mu.shape == (5, 3) and basis.component_cov.shape == (5, 3, 3)
    recon = np.einsum("nk,nks->ns", basis.h, basis.mu[None] + basis.c)
    np.testing.assert_allclose(recon, model.predict(t)[0], atol=1e-14)
    # the modulation is linear in the means
    shift = rng.normal(size=(5, 3))
    np.testing.assert_allclose(basis.modulation(basis.mu + shift) - basis.modulation(), basis.h @ shift, atol=1e-12)


def test_em_recovers_known_means_and_is_reproducible():
    rng = np.random.default_rng(0)
    true_means = np.array([[0.2, 1.0, -1.0], [1.0, -2.0, 0.5], [1.8, 0.5, 2.0]])
    X = np.concatenate([m + rng.normal(scale=[0.08, 0.1, 0.1], size=(400, 3)) for m in true_means])
    for init in ["time-bins", "kmeans"]:
        model = GMR(n_components=3, init=init, random_state=3).fit(X)
        order = np.argsort(model.means[:, 0])
        np.testing.assert_allclose(model.means[order], true_means, atol=0.03)
        np.testing.assert_allclose(model.priors, 1 / 3, atol=0.01)
        again = GMR(n_components=3, init=init, random_state=3).fit(X)
        np.testing.assert_array_equal(model.means, again.means)


def test_em_holds_blas_and_openmp_to_one_thread_while_it_runs(monkeypatch):
    """OpenBLAS's threads spin for a while after a call they share, taking the
    core a learner started next would use: EM keeps them out, and leaves the
    thread counts as it found them."""
    from sklearn.mixture import GaussianMixture
    from threadpoolctl import threadpool_info

    seen = []
    fit = GaussianMixture.fit

    def watched(self, X, y=None):
        seen.append({(i["internal_api"], i["filepath"]): i["num_threads"] for i in threadpool_info()})
        return fit(self, X, y)

    monkeypatch.setattr(GaussianMixture, "fit", watched)
    before = {(i["internal_api"], i["filepath"]): i["num_threads"] for i in threadpool_info()}
    X = np.column_stack([np.linspace(0, 1, 300), np.sin(np.linspace(0, 3, 300))])
    for init in ["time-bins", "kmeans"]:
        GMR(n_components=3, init=init).fit(X)
    assert len(seen) == 2 and all(seen)
    assert any(api in {"openblas", "mkl", "blis"} for api, _ in seen[0])
    assert all(n == 1 for counts in seen for n in counts.values()), seen
    after = {(i["internal_api"], i["filepath"]): i["num_threads"] for i in threadpool_info()}
    assert after == before
    # fits in several threads at once: each held to one thread, and the
    # counts restored after them
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(4) as pool:
        list(pool.map(lambda seed: GMR(n_components=3, random_state=seed).fit(X), range(8)))
    assert len(seen) == 10 and all(n == 1 for counts in seen for n in counts.values()), seen
    after = {(i["internal_api"], i["filepath"]): i["num_threads"] for i in threadpool_info()}
    assert after == before


def test_bic_selects_the_true_number_of_components():
    rng = np.random.default_rng(1)
    centers = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, -2.0], [3.0, 1.0]])
    X = np.concatenate([c + rng.normal(scale=0.1, size=(300, 2)) for c in centers])
    assert GMR.select(X, range(1, 8)).n_components == 4


def test_gmr_pipeline_feeds_the_dynamical_system(tmp_path):
    demos = make_demos(np.random.default_rng(4))
    model = GMR(n_components=5).fit(demos)
    ds = DynamicalSystem(duration=demos.mean_duration, dt=demos.dt, dof=3)
    mean, _ = model.predict(ds.times)
    start, goal = demos.mean_start(), demos.mean_goal()
    traj = ds.rollout(start, goal, mean)
    assert traj.final_distance < 0.05
    # the modulation alone retraces the mean demonstration
    alone = ds.rollout(start, goal, mean, mode="modulation")
    np.testing.assert_allclose(alone.positions[-1], demos.normalized().mean(axis=0)[-1], atol=0.05)
    model.save(tmp_path / "m.npz")
    back = GMR.load(tmp_path / "m.npz")
    np.testing.assert_array_equal(back.predict(ds.times)[0], mean)


def test_bad_models_raise_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="larger than the number of samples"):
        GMR(n_components=20).fit(np.random.default_rng(0).normal(size=(10, 3)))
    with pytest.raises(ValueError, match=r"covariances\[1\] is singular"):
        GMR.from_parameters([0.5, 0.5], [[0, 0], [1, 1]], [np.eye(2), np.zeros((2, 2))])
    with pytest.raises(ValueError, match="priors"):
        GMR.from_parameters([0.5, 0.6], [[0, 0], [1, 1]], [np.eye(2), np.eye(2)])
    with pytest.raises(ValueError, match="covariance must be"):
        GMR.from_parameters([1.0], [[0, 0]], [np.eye(2)]).predict([0.0], covariance="full")
    with pytest.raises(ValueError, match="EM failed"):
        X = np.column_stack([np.linspace(0, 1, 50), np.zeros(50)])
        GMR(n_components=2, reg_covar=0.0).fit(X)
    path = tmp_path / "old.npz"
    np.savez(path, format_version=np.array(99), priors=[1.0], means=[[0, 0]], covariances=[np.eye(2)])
    with pytest.raises(ValueError, match="format version 99"):
        GMR.load(path)
    with pytest.raises(RuntimeError, match="not fitted"):
        GMR().predict([0.0])
