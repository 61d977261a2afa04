"""Squared-exponential ARD kernel, eq. (16), its hyperparameters and the marginal likelihood.

``k(a, a') = sf^2 exp(-0.5 sum_d (a_d - a'_d)^2 / l_d^2)``, eq. (16) with ``L_a = diag(l)``,
has length scales ``l`` (one per input dimension, in the units of the standardised inputs)
and signal std ``sf``. The Gaussian noise std ``sn`` is that of the observation model,
eq. (14). Hyperparameters are optimised on the log scale, ``theta = [log l_1 .. log l_d,
log sf, log sn]``, by minimising the negative log marginal likelihood, eq. (17), with
conjugate gradients and its analytic gradient. As usual (and unlike the printed eq. (17))
the likelihood uses the noisy covariance ``K_y = K_aa + sn^2 I`` of eq. (15).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import minimize

from auv_gym._validation import finite_array, nonnegative, positive

__all__ = ["SEHyper", "fit_hyperparameters", "neg_log_marginal_likelihood", "se_ard"]


@dataclass(frozen=True)
class SEHyper:
    """SE-ARD hyperparameters: ``lengthscales`` (d,) and ``signal_std`` sf of eq. (16),
    ``noise_std`` sn (``sigma_eps`` of eq. (14))."""

    lengthscales: np.ndarray  # diagonal of L_a, eq. (16)
    signal_std: float  # sigma_f, eq. (16)
    noise_std: float  # sigma_eps, eq. (14)

    @property
    def theta(self) -> np.ndarray:
        """Log-scale vector ``[log l, log sf, log sn]``."""
        return np.concatenate(
            [np.log(self.lengthscales), [math.log(self.signal_std), math.log(self.noise_std)]]
        )

    @classmethod
    def from_theta(cls, theta: np.ndarray) -> SEHyper:
        theta = np.asarray(theta, dtype=float)
        return cls(np.exp(theta[:-2]), float(np.exp(theta[-2])), float(np.exp(theta[-1])))

    @classmethod
    def default(cls, dim: int) -> SEHyper:
        """Unit length scales and signal, noise 0.1 (standardised data)."""
        return cls(np.ones(dim), 1.0, 0.1)

    def checked_lengthscales(self) -> np.ndarray:
        """The length scales as a float array after checking every field (ValueError naming
        ``hyper.<field>``): a non-empty 1-D array of positive numbers, sf > 0, sn >= 0."""
        ell = finite_array("hyper.lengthscales", self.lengthscales, (None,))
        if not np.all(ell > 0.0):
            raise ValueError(f"hyper.lengthscales must be positive, got {self.lengthscales!r}")
        positive("hyper.signal_std", self.signal_std)
        nonnegative("hyper.noise_std", self.noise_std)
        return ell


def se_ard(a: np.ndarray, b: np.ndarray, hyper: SEHyper) -> np.ndarray:
    """Kernel matrix ``K[i, j] = k(a_i, b_j)``, eq. (16), for ``a`` (n, d) and ``b`` (m, d)."""
    a_s = np.atleast_2d(a) / hyper.lengthscales
    b_s = np.atleast_2d(b) / hyper.lengthscales
    sq = np.sum(a_s * a_s, axis=1)[:, None] + np.sum(b_s * b_s, axis=1)[None, :] - 2.0 * a_s @ b_s.T
    return hyper.signal_std**2 * np.exp(-0.5 * np.maximum(sq, 0.0))  # eq. (16)


def neg_log_marginal_likelihood(
    theta: np.ndarray, a: np.ndarray, y: np.ndarray
) -> tuple[float, np.ndarray]:
    """Negative log marginal likelihood, eq. (17), and its gradient w.r.t. ``theta``.

    ``-log p(y | a) = 0.5 y^T K_y^-1 y + 0.5 log|K_y| + 0.5 n log(2 pi)``, ``K_y = K + sn^2 I``.
    """
    hyper = SEHyper.from_theta(theta)
    n, dim = a.shape
    k = se_ard(a, a, hyper)
    k_y = k + (hyper.noise_std**2 + 1e-10) * np.eye(n)  # K_aa + sn^2 I, the y-block of eq. (15)
    factor = cho_factor(k_y, lower=True)
    alpha = cho_solve(factor, y)
    log_det = 2.0 * np.sum(np.log(np.diag(factor[0])))
    value = 0.5 * float(y @ alpha) + 0.5 * log_det + 0.5 * n * math.log(2.0 * math.pi)  # eq. (17)
    # dNLL/dtheta_j = 0.5 tr((K_y^-1 - alpha alpha^T) dK_y/dtheta_j)
    w = cho_solve(factor, np.eye(n)) - np.outer(alpha, alpha)
    grad = np.empty(dim + 2)
    for d in range(dim):
        diff2 = (a[:, d, None] - a[None, :, d]) ** 2 / hyper.lengthscales[d] ** 2
        grad[d] = 0.5 * np.sum(w * k * diff2)
    grad[dim] = np.sum(w * k)  # d/dlog sf: dK = 2 K
    grad[dim + 1] = np.trace(w) * hyper.noise_std**2  # d/dlog sn: dK_y = 2 sn^2 I
    return value, grad


def fit_hyperparameters(
    a: np.ndarray,
    y: np.ndarray,
    initial: SEHyper | None = None,
    maxiter: int = 50,
    min_noise_std: float = 0.0,
) -> SEHyper:
    """Minimise eq. (17) with conjugate gradients (``scipy.optimize.minimize(method="CG")``,
    ``maxiter`` iterations, as the authors' 50), from ``initial`` (default
    :meth:`SEHyper.default`). Log parameters are clipped to [-7, 7] for numerical safety, and
    the noise std is kept >= ``min_noise_std``: on noise-free data the likelihood drives it
    to zero and ``K + sn^2 I`` becomes so ill-conditioned that the posterior mean explodes
    outside the data (hundreds of N from a +-35 N training range)."""
    a = np.asarray(a, dtype=float)
    y = np.asarray(y, dtype=float)
    start = (initial or SEHyper.default(a.shape[1])).theta

    def objective(theta: np.ndarray) -> tuple[float, np.ndarray]:
        try:
            return neg_log_marginal_likelihood(np.clip(theta, -7.0, 7.0), a, y)
        except np.linalg.LinAlgError:
            return 1e10, np.zeros_like(theta)

    floor = math.log(min_noise_std) if min_noise_std > 0 else -7.0
    start[-1] = max(start[-1], floor)

    def bounded(theta: np.ndarray) -> tuple[float, np.ndarray]:
        theta = theta.copy()
        below = theta[-1] < floor
        theta[-1] = max(theta[-1], floor)
        value, grad = objective(theta)
        if below and grad[-1] > 0:
            grad[-1] = 0.0  # pinned at the floor
        return value, grad

    # eq. (17): theta_opt = argmin NLL
    result = minimize(bounded, start, jac=True, method="CG", options={"maxiter": maxiter})
    best = result.x.copy() if result.fun <= bounded(start)[0] else start
    best[-1] = max(best[-1], floor)
    return SEHyper.from_theta(np.clip(best, -7.0, 7.0))
