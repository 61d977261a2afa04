"""DF-GP combination weights over a past horizon, eqs. (26)-(27).

The weighted prediction with these weights, eqs. (28)-(29), is formed in
:class:`controllers.estimators.DFGPEstimator`.

Given, for K GPs, their one-step-ahead predictions ``mu[i, j]`` made at ``t-i-1`` for the
disturbance later measured as ``Delta[i]`` (i = 1..N, most recent first) and the horizon
weights ``alpha_i = exp(0.05 (N - i))`` of eq. (26a) (recent errors count more):

* :func:`lp_weights` -- the paper's problem, eq. (26) in the LP form of eq. (27):
  ``min_eta c^T eta`` over the simplex with ``c_j = sum_i alpha_i (mu[i, j] - Delta[i])^2``.
  A linear objective on the simplex is minimised at a vertex: ``eta = e_j*`` with
  ``j* = argmin_j c_j`` (the GP with the smallest weighted past error). Ties (equal
  ``c_j``): the lowest index, i.e. the first forgetting factor listed (the longest memory by
  default).
* :func:`qp_weights` -- the true convex combination (``df-gp-qp``, not in the paper):
  ``min_eta sum_i alpha_i (sum_j eta_j mu[i, j] - Delta[i])^2`` over the simplex, solved
  exactly by enumerating the supports (2^K - 1 equality-constrained least squares; K is
  small) and keeping the best feasible one.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

__all__ = ["horizon_weights", "lp_cost", "lp_weights", "qp_weights"]


def horizon_weights(n: int, rate: float = 0.05) -> np.ndarray:
    """``alpha_i = exp(rate (N - i))`` of eq. (26a) for i = 1..n (index 0 = most recent)."""
    i = np.arange(1, n + 1)
    return np.exp(rate * (n - i))  # alpha_i of eq. (26a)


def _check(mu: np.ndarray, delta: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, ...]:
    mu = np.asarray(mu, dtype=float)
    delta = np.asarray(delta, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    if mu.ndim != 2 or delta.shape != (mu.shape[0],) or alpha.shape != (mu.shape[0],):
        raise ValueError(
            f"mu must be (N, K) with delta and alpha (N,); got {mu.shape}, "
            f"{delta.shape}, {alpha.shape}"
        )
    if not (math.isfinite(mu.sum() + delta.sum()) and alpha.min(initial=0.0) >= 0):
        raise ValueError("mu, delta must be finite and alpha >= 0")
    return mu, delta, alpha


def lp_cost(mu: np.ndarray, delta: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """The cost vector ``c`` of eq. (27a), shape (K,) (the objective of eq. (26a) is
    ``c^T eta``)."""
    mu, delta, alpha = _check(mu, delta, alpha)
    return alpha @ (mu - delta[:, None]) ** 2  # eq. (27a): c_j = sum_i alpha_i (mu - Delta)^2


def lp_weights(mu: np.ndarray, delta: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Optimal ``eta`` of the LP, eq. (26) or equivalently eq. (27), in closed form (a simplex
    vertex). With no history (N = 0) the weights are uniform."""
    mu = np.asarray(mu, dtype=float)
    k = mu.shape[1] if mu.ndim == 2 else 0
    if mu.ndim == 2 and mu.shape[0] == 0:
        return np.full(k, 1.0 / k)
    c = lp_cost(mu, delta, alpha)
    # eq. (26b) / eq. (27b) (sum eta = 1) and eq. (26c) / eq. (27c) (eta >= 0): the
    # minimiser of c^T eta on this simplex is a vertex
    eta = np.zeros(c.size)
    eta[int(np.argmin(c))] = 1.0  # argmin returns the first of equal minima: the tie rule
    return eta


def qp_weights(mu: np.ndarray, delta: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Simplex-constrained weighted least squares (exact, by support enumeration): the
    constraints of eqs. (26b)-(26c), but the error of the *combined* prediction as the
    objective (not the paper's)."""
    mu = np.asarray(mu, dtype=float)
    if mu.ndim == 2 and mu.shape[0] == 0:
        return np.full(mu.shape[1], 1.0 / mu.shape[1])
    mu, delta, alpha = _check(mu, delta, alpha)
    k = mu.shape[1]
    if k > 10:
        raise ValueError(f"qp_weights enumerates supports: K = {k} is too large (<= 10)")
    sw = np.sqrt(alpha)
    a = mu * sw[:, None]
    b = delta * sw
    gram = a.T @ a
    rhs = a.T @ b
    best, best_cost = None, math.inf
    for size in range(1, k + 1):
        for support in itertools.combinations(range(k), size):
            idx = list(support)
            # KKT of min ||A_S e - b||^2 s.t. 1^T e = 1: [2G 1; 1^T 0][e; nu] = [2 r; 1]
            kkt = np.zeros((size + 1, size + 1))
            kkt[:size, :size] = 2.0 * gram[np.ix_(idx, idx)]
            kkt[:size, size] = 1.0
            kkt[size, :size] = 1.0
            b_kkt = np.r_[2.0 * rhs[idx], 1.0]
            try:
                sol = np.linalg.solve(kkt, b_kkt)
            except np.linalg.LinAlgError:  # collinear predictors: minimum-norm solution
                sol = np.linalg.lstsq(kkt, b_kkt, rcond=None)[0]
            e = sol[:size]
            if np.any(e < -1e-12):
                continue
            eta = np.zeros(k)
            eta[idx] = np.clip(e, 0.0, None)
            eta /= eta.sum()
            cost = float(np.sum((a @ eta - b) ** 2))
            if cost < best_cost - 1e-15:
                best, best_cost = eta, cost
    return best
