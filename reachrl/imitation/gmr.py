"""Gaussian mixture model of ``[t, joint velocities]`` and Gaussian mixture
regression (paper section 2.1, eq 1-7).

EM is scikit-learn's ``GaussianMixture``; this module adds the paper's
deterministic initialisation, the regression of velocity on time, and the
*modulation basis* tables ``h, c, Sigma, mu`` that are the whole interface to
the Rust core: the modulation is linear in the means the learner adapts,
``xi_dot_m(t_n) = sum_k h[n, k] (mu[k] + c[n, k])``.
"""

from __future__ import annotations

import contextlib
import functools
import os
import threading
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._arrays import Float, as_array
from .._io import write_npz
from .demos import Demonstrations

FORMAT_VERSION = 1
#: The default floor added to every covariance's diagonal by EM.
REG_COVAR = 1e-6
Init = Literal["time-bins", "kmeans"]
CovarianceForm = Literal["paper", "exact"]


@dataclass(frozen=True)
class ModulationBasis:
    """The tables GMR hands to the Rust core, for N time samples,
    K components and s joints.

    Attributes
    ----------
    t : (N,) times.
    h : (N, K) responsibilities ``h_k(t_n)`` (eq 6).
    c : (N, K, s) offsets ``S_k,xdt S_kt^-1 (t_n - mu_kt)``.
    sigma : (N, s, s) the regression covariance ``Sigma(t_n)`` (eq 7).
    mu : (K, s) the velocity means ``mu_k,xd``: the policy parameters.
    component_cov : (K, s, s) each component's conditional velocity
        covariance ``S_k = S_k,xd - S_k,xdt S_kt^-1 S_k,txd``.
    """

    t: Float
    h: Float
    c: Float
    sigma: Float
    mu: Float
    component_cov: Float

    def modulation(self, mu: ArrayLike | None = None) -> Float:
        """``xi_dot_m(t_n) = sum_k h[n,k] (mu[k] + c[n,k])`` for means ``mu``
        (default: the fitted ones), shape (N, s)."""
        m = self.mu if mu is None else as_array(mu, "mu", self.mu.shape)
        return np.einsum("nk,nks->ns", self.h, m[None, :, :] + self.c)


class GMR:
    """A Gaussian mixture over ``[t, xi_dot]`` and the regression of the
    velocity ``xi_dot`` on time.

    Parameters
    ----------
    n_components : int
        Number of Gaussians K (the paper's tasks: 6).
    init : {"time-bins", "kmeans"}
        ``"time-bins"`` (default) starts EM from K equal bins of the time
        axis, deterministic and the usual practice of the authors' group;
        ``"kmeans"`` is scikit-learn's k-means start.
    reg_covar : float
        Added to the diagonal of every covariance during EM (a floor that
        keeps components from collapsing onto a line of samples).
    random_state : int
        Seed for scikit-learn (k-means start, tie breaks).
    max_iter, tol : EM's limits.
    """

    def __init__(
        self,
        n_components: int = 6,
        init: Init = "time-bins",
        reg_covar: float = REG_COVAR,
        random_state: int = 0,
        max_iter: int = 500,
        tol: float = 1e-6,
    ) -> None:
        if int(n_components) < 1:
            raise ValueError(f"n_components must be at least 1, got {n_components}")
        if init not in ("time-bins", "kmeans"):
            raise ValueError(f"init must be 'time-bins' or 'kmeans', got {init!r}")
        if not (np.isfinite(reg_covar) and reg_covar >= 0):
            raise ValueError(f"reg_covar must be non-negative, got {reg_covar}")
        self.n_components = int(n_components)
        self.init: Init = init
        self.reg_covar = float(reg_covar)
        self.random_state = int(random_state)
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.priors: Float | None = None
        self.means: Float | None = None
        self.covariances: Float | None = None
        self.converged: bool | None = None

    # -- construction --------------------------------------------------------
    @classmethod
    def from_parameters(cls, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike) -> GMR:
        """A model from its parameters: ``priors (K,)``, ``means (K, 1+s)`` and
        ``covariances (K, 1+s, 1+s)`` over ``[t, velocities]``, time first."""
        pri = np.asarray(priors, dtype=np.float64)
        if pri.ndim != 1 or len(pri) == 0:
            raise ValueError(f"priors must have shape (K,), got {pri.shape}")
        K = len(pri)
        mea = np.asarray(means, dtype=np.float64)
        if mea.ndim != 2 or mea.shape[0] != K or mea.shape[1] < 2:
            raise ValueError(f"means must have shape ({K}, 1 + s) with s >= 1, got {mea.shape}")
        d = mea.shape[1]
        cov = as_array(covariances, "covariances", (K, d, d))
        pri = as_array(pri, "priors", (K,))
        mea = as_array(mea, "means", (K, d))
        if np.any(pri < 0) or not np.isclose(pri.sum(), 1.0, atol=1e-8):
            raise ValueError(f"priors must be non-negative and sum to 1, got sum {pri.sum()}")
        for k in range(K):
            if not np.allclose(cov[k], cov[k].T, atol=1e-12 * max(1.0, np.abs(cov[k]).max())):
                raise ValueError(f"covariances[{k}] is not symmetric")
            try:
                np.linalg.cholesky(cov[k])
            except np.linalg.LinAlgError:
                raise ValueError(f"covariances[{k}] is singular or not positive definite") from None
        model = cls(n_components=K)
        model.priors, model.means, model.covariances = pri, mea, cov
        model.converged = True
        return model

    def fit(self, data: Demonstrations | ArrayLike, duration: float | None = None) -> GMR:
        """Fit the mixture by EM on rows ``[t, xi_dot]``: a
        :class:`Demonstrations` (its :meth:`~Demonstrations.training_data`) or
        an ``(M, 1 + s)`` array."""
        X = self._data(data, duration)
        K = self.n_components
        if K > len(X):
            raise ValueError(f"n_components={K} is larger than the number of samples ({len(X)})")
        kw = dict(
            n_components=K,
            covariance_type="full",
            reg_covar=self.reg_covar,
            random_state=self.random_state,
            max_iter=self.max_iter,
            tol=self.tol,
        )
        # scikit-learn is imported here, not at module load: it costs ~0.6 s.
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.mixture import GaussianMixture

        with warnings.catch_warnings(), _one_thread():
            if self.init == "time-bins":
                weights, means, precisions = self._time_bins(X)
                gm = GaussianMixture(weights_init=weights, means_init=means, precisions_init=precisions, **kw)
            else:
                gm = GaussianMixture(init_params="kmeans", **kw)
            warnings.simplefilter("ignore", ConvergenceWarning)
            try:
                gm.fit(X)
            except ValueError as exc:
                raise ValueError(f"EM failed ({exc}); a larger reg_covar or fewer components may help") from None
        self.priors = gm.weights_.copy()
        self.means = gm.means_.copy()
        self.covariances = gm.covariances_.copy()
        self.converged = bool(gm.converged_)
        self._gm = gm
        return self

    @classmethod
    def select(
        cls,
        data: Demonstrations | ArrayLike,
        n_components: Iterable[int] = range(2, 11),
        duration: float | None = None,
        **kwargs: Any,
    ) -> GMR:
        """Fit one model per K in ``n_components`` and return the one of lowest
        BIC (Bayesian information criterion); ``kwargs`` go to :class:`GMR`."""
        X = cls._data(data, duration)
        best, best_bic = None, np.inf
        for K in n_components:
            if K > len(X):
                break
            model = cls(n_components=K, **kwargs).fit(X)
            b = model.bic(X)
            if b < best_bic:
                best, best_bic = model, b
        if best is None:
            raise ValueError("no candidate number of components fits the data")
        return best

    @staticmethod
    def _data(data: Demonstrations | ArrayLike, duration: float | None = None) -> Float:
        if isinstance(data, Demonstrations):
            return data.training_data(duration)
        X = np.asarray(data, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] < 2:
            raise ValueError(f"training data must have shape (M, 1 + s) of rows [t, velocities], got {X.shape}")
        return as_array(X, "training data", (None, X.shape[1]))

    def _time_bins(self, X: Float) -> tuple[Float, Float, Float]:
        """Initial weights, means and precisions from K equal time bins."""
        K, d = self.n_components, X.shape[1]
        t = X[:, 0]
        edges = np.linspace(t.min(), t.max(), K + 1)
        idx = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, K - 1)
        overall = np.cov(X.T) + self.reg_covar * np.eye(d)
        if np.linalg.cond(overall) > 1e14:
            raise ValueError(
                "EM failed: the training data's covariance is singular (a joint that never moves?); use reg_covar > 0"
            )
        weights, means, precisions = np.empty(K), np.empty((K, d)), np.empty((K, d, d))
        for k in range(K):
            members = X[idx == k]
            weights[k] = max(len(members), 1)
            if len(members) > d:
                cov = np.cov(members.T) + self.reg_covar * np.eye(d)
                if np.linalg.cond(cov) > 1e12:
                    cov = overall
            else:
                cov = overall
            means[k] = members.mean(axis=0) if len(members) else np.r_[(edges[k] + edges[k + 1]) / 2, X[:, 1:].mean(0)]
            precisions[k] = np.linalg.inv(cov)
        return weights / weights.sum(), means, precisions

    # -- queries -------------------------------------------------------------
    def _fitted(self) -> tuple[Float, Float, Float]:
        """The priors, means and covariances; an error if the model is not fitted."""
        if self.priors is None or self.means is None or self.covariances is None:
            raise RuntimeError("the model is not fitted: call fit() or build it with from_parameters()")
        return self.priors, self.means, self.covariances

    @property
    def dof(self) -> int:
        """Number of output dimensions s (joints)."""
        return self._fitted()[1].shape[1] - 1

    def bic(self, data: Demonstrations | ArrayLike) -> float:
        """Bayesian information criterion of the model on ``data`` (lower is better)."""
        X = self._data(data)
        K, d = self.n_components, X.shape[1]
        n_params = K * d + K * d * (d + 1) / 2 + K - 1
        return float(-2 * self.log_likelihood(X).sum() + n_params * np.log(len(X)))

    def log_likelihood(self, X: ArrayLike) -> Float:
        """``log p(v)`` of each row of ``X`` under the mixture (eq 1-2)."""
        priors, means, covs = self._fitted()
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        comp = np.stack([_log_gauss(X, means[k], covs[k]) for k in range(self.n_components)], axis=1)
        out: Float = _logsumexp(comp + np.log(priors))[:, 0]
        return out

    def _conditioning(self) -> tuple[Float, Float, Float, Float, Float]:
        """Per component: time mean and variance, velocity mean, the slope
        ``S_k,xdt S_kt^-1`` and the conditional covariance ``S_k``."""
        _, means, covs = self._fitted()
        mu_t = means[:, 0]
        s_t = covs[:, 0, 0]
        mu_x = means[:, 1:]
        s_xt = covs[:, 1:, 0]
        s_x = covs[:, 1:, 1:]
        slope = s_xt / s_t[:, None]  # S_k,xdt S_kt^-1, (K, s)
        cond = s_x - np.einsum("ki,kj->kij", s_xt, s_xt) / s_t[:, None, None]
        return mu_t, s_t, mu_x, slope, cond

    def responsibilities(self, t: ArrayLike) -> Float:
        """``h_k(t)`` (eq 6) for every time, shape (N, K); computed in log
        space, so times far from every component still get finite weights
        (those of the nearest components in the Mahalanobis sense)."""
        priors = self._fitted()[0]
        t = as_array(np.atleast_1d(t), "t", (None,))
        mu_t, s_t, *_ = self._conditioning()
        logp = np.log(priors)[None, :] - 0.5 * (
            np.log(2 * np.pi * s_t)[None, :] + (t[:, None] - mu_t[None, :]) ** 2 / s_t[None, :]
        )
        h: Float = np.exp(logp - _logsumexp(logp))
        return h

    def predict(self, t: ArrayLike, covariance: CovarianceForm = "paper") -> tuple[Float, Float]:
        """Expected velocity (eq 5) and its covariance at times ``t``.

        ``covariance="paper"`` is eq 7, ``sum_k h_k^2 S_k``; ``"exact"`` is
        the conditional mixture's covariance by the law of total variance,
        ``sum_k h_k (S_k + (m_k - m)(m_k - m)^T)``. Returns the mean
        ``(N, s)`` and the covariance ``(N, s, s)``.
        """
        if covariance not in ("paper", "exact"):
            raise ValueError(f"covariance must be 'paper' or 'exact', got {covariance!r}")
        basis = self.modulation_basis(t)
        mean = basis.modulation()
        if covariance == "paper":
            return mean, basis.sigma
        comp_means = basis.mu[None, :, :] + basis.c  # (N, K, s)
        dev = comp_means - mean[:, None, :]
        cov = np.einsum("nk,kij->nij", basis.h, basis.component_cov) + np.einsum("nk,nki,nkj->nij", basis.h, dev, dev)
        return mean, cov

    def modulation_basis(self, t: ArrayLike) -> ModulationBasis:
        """The tables ``h (N,K)``, ``c (N,K,s)``, ``Sigma (N,s,s)`` (eq 7) and
        ``mu (K,s)``, plus the components' conditional
        covariances ``S_k (K,s,s)`` that the episodic exploration uses."""
        t = as_array(np.atleast_1d(t), "t", (None,))
        h = self.responsibilities(t)
        mu_t, _, mu_x, slope, cond = self._conditioning()
        c = slope[None, :, :] * (t[:, None] - mu_t[None, :])[:, :, None]
        sigma = np.einsum("nk,kij->nij", h**2, cond)
        return ModulationBasis(t=t, h=h, c=c, sigma=sigma, mu=mu_x.copy(), component_cov=cond)

    # -- files ---------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the fitted parameters to ``.npz`` with a format version, atomically."""
        priors, means, covs = self._fitted()
        return write_npz(
            Path(path),
            format_version=np.array(FORMAT_VERSION),
            priors=priors,
            means=means,
            covariances=covs,
            settings=np.array([self.reg_covar, self.random_state, self.max_iter, self.tol]),
            init=np.array(self.init),
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> GMR:
        """Read a model written by :meth:`save`; refuses other format versions."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"no model file {str(path)!r}")
        with np.load(path) as z:
            version = int(z["format_version"]) if "format_version" in z.files else None
            if version != FORMAT_VERSION:
                raise ValueError(f"{path}: GMR format version {version}, this reachrl reads version {FORMAT_VERSION}")
            model = cls.from_parameters(z["priors"], z["means"], z["covariances"])
            reg, seed, max_iter, tol = z["settings"]
            init = str(z["init"])
            if init not in ("time-bins", "kmeans"):
                raise ValueError(f"{path}: unknown init {init!r}")
            model.init = "kmeans" if init == "kmeans" else "time-bins"
        model.reg_covar, model.random_state, model.max_iter, model.tol = float(reg), int(seed), int(max_iter), float(tol)
        return model


def _log_gauss(X: Float, mean: Float, cov: Float) -> Float:
    """``log N(x; mean, cov)`` of each row (eq 2), by a Cholesky factor."""
    L = np.linalg.cholesky(cov)
    z = np.linalg.solve(L, (X - mean).T)
    return -0.5 * (np.sum(z**2, axis=0) + len(mean) * np.log(2 * np.pi)) - np.log(np.diag(L)).sum()


def _logsumexp(a: Float) -> Float:
    """``log sum_k exp(a[:, k])`` of each row, shape (N, 1), shifted by the
    row's largest term so nothing overflows. NumPy alone: SciPy's import
    costs the commands more than half a second."""
    top = np.max(a, axis=1, keepdims=True)
    top = np.where(np.isfinite(top), top, 0.0)
    out: Float = top + np.log(np.sum(np.exp(a - top), axis=1, keepdims=True))
    return out


@functools.cache
def _controller() -> Any:
    """threadpoolctl's view of the loaded BLAS and OpenMP libraries, taken
    once (a scan costs ~3 ms; a limit through it, ~0.05 ms)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


_one_fit_at_a_time = threading.Lock()


@contextlib.contextmanager
def _one_thread() -> Iterator[None]:
    """BLAS and OpenMP held to one thread while EM runs. Its matrices have a
    few columns and some hundred rows, which threads do not speed up, and
    OpenBLAS's threads spin for about 0.1 s after each call they share: on
    a machine of few cores they take the core that a learner started next
    would run its lanes on (docs/benchmarks.md, "The learner's own loops, a
    path's clearance, a fit's BLAS threads"). OpenBLAS's count is the
    process's, and two limits at once would restore each other's: fits in
    several threads take turns."""
    with _one_fit_at_a_time, _controller().limit(limits=1):
        yield
