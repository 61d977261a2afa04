"""Adaptive sparse GP with forgetting (ASGP, Section V-B), eqs. (20)-(23), K factors at once.

DF-GP (Algorithm 1) runs K ASGPs that share the data set ``D = D^1 ∪ D^2`` and the
hyperparameters and differ only in the forgetting factor ``lambda_j``. :class:`ForgettingSparseGP`
holds the data window once, evaluates every kernel vector once, and keeps the per-``lambda``
quantities side by side (leading axis of length K).

Data window (Section V-C). ``D^1`` is the static set given to :meth:`~ForgettingSparseGP.fit`
(the first 10 s in the authors' runs); ``D^2`` is a FIFO of at most ``window`` samples fed by
:meth:`~ForgettingSparseGP.add` (10 in the authors' runs). The ``n = n1 + n2`` points are
ordered oldest first, ``D^1`` (in the given order) then ``D^2`` by arrival.

Forgetting, eq. (22): ``Lambda = diag(lambda^(n-1), ..., lambda^0)``: point ``i`` (0-based,
oldest first) has weight ``lambda^(n-1-i)``, the newest weight 1. Because ``D^1`` is always the
oldest block, ``D^1`` point ``i`` has weight ``lambda^(n2) * lambda^(n1-1-i)``: these weights
shrink only while ``D^2`` fills up; once ``D^2`` holds ``window`` samples they are fixed at
``lambda^window * lambda^(n1-1-i)``. ``D^2`` sample of age ``r`` (0 = newest) has weight
``lambda^r``.

Posterior, eqs. (20), (21) and (23), with inducing inputs ``s`` (M of them) and training
inputs ``a``::

    B_lambda        = (K_ss + sigma^-2 K_sa Lambda K_as)^-1                  # eq. (23)
    mu_*(lambda)    = sigma^-2 k_*s B_lambda K_sa Lambda y                   # eq. (20)
    Sigma_*(lambda) = k_** + k_*s (B_lambda - K_ss^-1) k_s*                  # eq. (21)

``sigma`` is the fixed noise level of eqs. (20)-(23) (0.1 in the authors' code, independent
of the optimised ``hyper.noise_std``). The variance is that of the latent ``f`` (no noise).

The recursion of the accumulators, the lazy Cholesky solve, the three inducing modes
(``"fixed"``, ``"inputs"``, ``"dynamic"``) and the classes that implement them are derived in
``docs/equations.md`` (*ASGP: recursion, solve and inducing points*).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from scipy.linalg import lapack

from auv_gym._validation import choice, finite_array, integer, positive, unit_interval
from controllers.gp.kernels import SEHyper, se_ard

__all__ = ["INDUCING_MODES", "REBUILD_EVERY", "ForgettingSparseGP"]

INDUCING_MODES = ("fixed", "inputs", "dynamic")
"""Accepted values of ``inducing``."""

REBUILD_EVERY = 10_000
"""``S2, w2`` are recomputed from the ``D^2`` ring after this many recursive updates."""

_JITTER = 1e-8
"""Relative jitter: ``K_ss + 1e-8 sf^2 I`` (modes ``"fixed"``, ``"dynamic"``)."""

_DUPLICATE_CORR = 1.0 - 1e-6
"""Farthest-point selection stops when every remaining input is this correlated with the set."""


def _positive_definite_factor(matrix: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor (upper triangle zeroed) via LAPACK ``dpotrf``.

    A matrix that is positive definite in exact arithmetic can fail in floating point when
    it is badly conditioned (nearly collinear inducing points, large ``sigma^-2`` terms).
    Then, as GPyTorch's ``psd_safe_cholesky`` does, a diagonal jitter of 1e-10, 1e-9, ...,
    1e-5 times the mean diagonal is added until the factorisation succeeds. Matrices that
    factor at once are untouched."""
    factor, info = lapack.dpotrf(matrix, lower=1, clean=1)
    if info == 0:
        return factor
    scale = float(np.mean(np.diag(matrix)))
    for exponent in range(-10, -4):
        jittered = matrix + (scale * 10.0**exponent) * np.eye(matrix.shape[0])
        factor, retry = lapack.dpotrf(jittered, lower=1, clean=1)
        if retry == 0:
            return factor
    raise np.linalg.LinAlgError(f"matrix is not positive definite (dpotrf info={info})")


def _lower_inverse(factor: np.ndarray) -> np.ndarray:
    """Inverse of a lower-triangular matrix via LAPACK ``dtrtri``."""
    inverse, info = lapack.dtrtri(factor, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular triangular factor (dtrtri info={info})")
    return inverse


class ForgettingSparseGP:
    """ASGP, eqs. (20)-(23), with one shared data window and K forgetting factors.

    Args:
        hyper: SE-ARD hyperparameters of eq. (16); ``hyper.lengthscales`` fixes the input size
            d. ``hyper.noise_std`` is not used: eqs. (20)-(23) use ``sigma``.
        lambdas: forgetting factors ``lambda_j`` in (0, 1] of eq. (22), K >= 1 of them.
        sigma: noise standard deviation ``sigma_eps`` of eqs. (20), (21), (23), > 0.
        window: capacity of the FIFO ``D^2`` (>= 1).
        inducing: ``"fixed"``, ``"inputs"`` or ``"dynamic"`` (see the module docstring).
        num_inducing: maximum number M of inducing points (``"fixed"``, ``"dynamic"``).
        novelty: residual-variance threshold in (0, 1) of the ``"dynamic"`` rule, as a
            fraction of ``sf^2``.

    Before :meth:`fit` :meth:`predict` returns the prior (mean 0, variance ``sf^2``) and
    :meth:`add` raises ``RuntimeError``. Inputs must be finite with ``|a / l| < 1e150``.

    The GP holds the data window (``D^1``, the ``D^2`` ring and their weights); what the
    inducing mode derives from it -- the inducing set, the accumulators or kernel matrix,
    the factors and the prediction -- is the job of one :class:`_InducingStrategy`, chosen
    here.
    """

    def __init__(
        self,
        hyper: SEHyper,
        lambdas: Sequence[float] = (1.0,),
        sigma: float = 0.1,
        window: int = 10,
        inducing: str = "fixed",
        num_inducing: int = 30,
        novelty: float = 1e-3,
    ) -> None:
        lengthscales = hyper.checked_lengthscales()
        lam = finite_array("lambdas", lambdas, (None,))
        for value in lam:
            unit_interval("lambdas", float(value), closed_right=True)
        sigma = positive("sigma", sigma)
        window = integer("window", window, 1)
        choice("inducing", inducing, INDUCING_MODES)
        num_inducing = integer("num_inducing", num_inducing, 1)
        novelty = unit_interval("novelty", novelty)

        self._hyper = hyper
        self._dim = lengthscales.size
        self._inv_ell = 1.0 / lengthscales
        self._sf2 = float(hyper.signal_std) ** 2
        self._log_sf2 = math.log(self._sf2)
        self._lam = lam.copy()
        self._lam_col = lam[:, None].copy()  # (K, 1)
        self._lam_w = lam ** int(window)  # lambda^window
        self._lam_w_col = self._lam_w[:, None].copy()
        self._sigma2 = float(sigma) ** 2
        self._inv_sigma2 = 1.0 / self._sigma2
        self._window = int(window)
        self._m_max = int(num_inducing)
        self._novelty = float(novelty)
        self._fitted = False
        self._n1 = 0
        self._count = 0  # add() calls since fit
        self._strategy: _InducingStrategy = _STRATEGIES[inducing](self)

    # ------------------------------------------------------------------ properties
    @property
    def hyper(self) -> SEHyper:
        """Kernel hyperparameters of eq. (16)."""
        return self._hyper

    @property
    def lambdas(self) -> np.ndarray:
        """Forgetting factors (K,) (copy)."""
        return self._lam.copy()

    @property
    def sigma(self) -> float:
        """Noise standard deviation of eqs. (20)-(23)."""
        return math.sqrt(self._sigma2)

    @property
    def window(self) -> int:
        """Capacity of the FIFO ``D^2``."""
        return self._window

    @property
    def inducing(self) -> str:
        """Inducing-point mode."""
        return self._strategy.name

    @property
    def n1(self) -> int:
        """Size of ``D^1``."""
        return self._n1

    @property
    def n2(self) -> int:
        """Current size of ``D^2``."""
        return min(self._count, self._window)

    @property
    def n(self) -> int:
        """Current number of training points ``n1 + n2``."""
        return self._n1 + self.n2

    @property
    def inducing_points(self) -> np.ndarray:
        """Inducing inputs (M, d) (copy); for ``"inputs"`` the training inputs, oldest first."""
        if not self._fitted:
            return np.zeros((0, self._dim))
        return self._strategy.inducing_points()

    @property
    def training_inputs(self) -> np.ndarray:
        """Training inputs (n, d) -- ``D^1`` then ``D^2`` oldest .. newest (copy)."""
        if not self._fitted:
            return np.zeros((0, self._dim))
        return np.concatenate([self._x1, self._x2[self._ring_order()]])

    @property
    def training_targets(self) -> np.ndarray:
        """Training targets (n,), same order as :attr:`training_inputs` (copy)."""
        if not self._fitted:
            return np.zeros(0)
        return np.concatenate([self._y1, self._y2[self._ring_order()]])

    @property
    def weights(self) -> np.ndarray:
        """Diagonal of ``Lambda``, eq. (22), per factor, (K, n), oldest first --
        ``lambda^(n-1-i)``."""
        return self._lam[:, None] ** np.arange(self.n - 1, -1, -1, dtype=float)[None, :]  # eq. (22)

    @property
    def S(self) -> np.ndarray:
        """``S_j = K_sa Lambda_j K_as`` of eq. (23), (K, M, M), in the order of
        :attr:`inducing_points`."""
        self._require_fit()
        return self._strategy.S()

    @property
    def w(self) -> np.ndarray:
        """``w_j = K_sa Lambda_j y`` of eq. (20), (K, M), in the order of
        :attr:`inducing_points`."""
        self._require_fit()
        return self._strategy.w()

    # ------------------------------------------------------------------ helpers
    def _require_fit(self) -> None:
        if not self._fitted:
            raise RuntimeError("ForgettingSparseGP: call fit(a, y) first")

    def _scaled_point(self, name: str, value: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Validate a (d,) input -> (input, input / l, ``|input / l|^2 / 2``)."""
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be a real array: {exc}") from exc
        if arr.shape != (self._dim,):
            raise ValueError(f"{name} must have shape ({self._dim},), got {np.shape(value)}")
        scaled = arr * self._inv_ell
        half_sq = 0.5 * float(scaled.dot(scaled))
        if not math.isfinite(half_sq):  # NaN/inf anywhere in the input
            raise ValueError(f"{name} must be finite (no NaN/inf), got {arr}")
        return arr, scaled, half_sq

    def _consts(self, scaled: np.ndarray) -> np.ndarray:
        """Per-point kernel constants ``log sf^2 - |p / l|^2 / 2`` for scaled points (m, d)."""
        return self._log_sf2 - 0.5 * np.einsum("ij,ij->i", scaled, scaled)

    @staticmethod
    def _kvec(
        points_scaled: np.ndarray,
        consts: np.ndarray,
        a_scaled: np.ndarray,
        half_sq: float,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """``k(p_i, a)``, eq. (16), for scaled points (m, d) with constants (m,) -> (m,)."""
        e = np.dot(points_scaled, a_scaled, out=out)
        e += consts
        e -= half_sq
        return np.exp(e, out=e)  # eq. (16), log form

    def _ring_order(self) -> np.ndarray:
        """Ring slots of ``D^2``, oldest .. newest."""
        oldest = self._count % self._window if self._count >= self._window else 0
        return (oldest + np.arange(self.n2)) % self._window

    def _ring_weights(self) -> np.ndarray:
        """Weights ``lambda^age`` of ring slots ``0 .. n2-1`` (K, n2), age 0 = newest."""
        newest = (self._count - 1) % self._window
        ages = (newest - np.arange(self.n2)) % self._window
        return self._lam[:, None] ** ages[None, :].astype(float)  # eq. (22), D^2 block

    def _lam_n2(self) -> np.ndarray:
        """``lambda^(n2)``: common factor of the ``D^1`` weights (K,)."""
        return self._lam**self.n2  # eq. (22)

    def _d1_weights(self) -> np.ndarray:
        """``lambda^(n1-1-i)``, the ``D^1`` weights without the ``lambda^(n2)`` factor (K, n1)."""
        # eq. (22), D^1 block (times lambda^(n2))
        return self._lam[:, None] ** np.arange(self._n1 - 1, -1, -1, dtype=float)[None, :]

    # ------------------------------------------------------------------ fit
    def fit(self, a: np.ndarray, y: np.ndarray) -> None:
        """Set the static set ``D^1`` = (a (n1, d), y (n1,)), choose the inducing points and
        empty ``D^2``."""
        a_arr = finite_array("a", a, (None, self._dim))
        y_arr = finite_array("y", y, (a_arr.shape[0],))

        n1, win, dim = a_arr.shape[0], self._window, self._dim
        self._n1 = n1
        self._count = 0
        self._x1 = a_arr.copy()  # D^1 part of the data set, eq. (13)
        self._y1 = y_arr.copy()
        self._x2 = np.zeros((win, dim))
        self._y2 = np.zeros(win)
        self._dirty = True
        self._fitted = True
        self._strategy.fit(a_arr, y_arr, a_arr * self._inv_ell)

    # ------------------------------------------------------------------ add
    def add(self, a: np.ndarray, y: float) -> None:
        """Append the newest sample ``(a (d,), y)`` to ``D^2`` (its oldest sample leaves when
        ``D^2`` is full) and update the accumulators (see the module docstring)."""
        self._require_fit()
        a_arr, a_s, half_sq = self._scaled_point("a", a)
        if type(y) is float:
            y_val = y
        else:
            y_np = np.asarray(y, dtype=float)
            if y_np.ndim != 0:
                raise ValueError(f"y must be a finite scalar, got shape {y_np.shape}")
            y_val = float(y_np)
        if not math.isfinite(y_val):
            raise ValueError(f"y must be a finite scalar, got {y!r}")
        slot = self._count % self._window
        full = self._count >= self._window
        self._dirty = True
        self._x2[slot] = a_arr
        self._y2[slot] = y_val
        self._count += 1  # the sample is in D^2: n2, the ring's order and weights count it
        self._strategy.add(a_arr, a_s, half_sq, y_val, slot, full)

    # ------------------------------------------------------------------ predict
    def predict(self, a_star: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean, eq. (20), and latent variance, eq. (21), at ``a_star`` (d,), one per
        forgetting factor: two arrays of shape (K,)."""
        _, a_s, half_sq = self._scaled_point("a_star", a_star)
        if not self._fitted:
            k_lam = self._lam.size
            return np.zeros(k_lam), np.full(k_lam, self._sf2)
        if self._dirty:
            self._strategy.factorise()
            self._dirty = False
        return self._strategy.predict(a_s, half_sq)


class _InducingStrategy(ABC):
    """The steps of :class:`ForgettingSparseGP` that depend on the inducing mode (see the
    module docstring): what is derived from the GP's data window, and the prediction.

    Each method is called by the GP once its own part is done: :meth:`fit` after ``D^1`` is
    set and ``D^2`` emptied, :meth:`add` after the sample is stored in its ring ``slot`` and
    counted (``full``: ``D^2`` was full, the sample replaced the oldest), :meth:`factorise`
    at the first prediction after a change.
    """

    name: ClassVar[str]
    """The mode's value of ``inducing``."""

    def __init__(self, gp: ForgettingSparseGP) -> None:
        self.gp = gp

    @abstractmethod
    def inducing_points(self) -> np.ndarray:
        """Inducing inputs (M, d) (copy)."""

    @abstractmethod
    def S(self) -> np.ndarray:
        """``S_j = K_sa Lambda_j K_as`` of eq. (23), (K, M, M)."""

    @abstractmethod
    def w(self) -> np.ndarray:
        """``w_j = K_sa Lambda_j y`` of eq. (20), (K, M)."""

    @abstractmethod
    def fit(self, a: np.ndarray, y: np.ndarray, a_scaled: np.ndarray) -> None:
        """Choose the inducing points on ``D^1`` (a (n1, d), y (n1,), ``a / l``) and build
        what the mode keeps."""

    @abstractmethod
    def add(
        self, a: np.ndarray, a_s: np.ndarray, half_sq: float, y: float, slot: int, full: bool
    ) -> None:
        """Take the newest sample ``(a, y)`` (``a_s = a / l``, ``half_sq = |a_s|^2 / 2``)."""

    @abstractmethod
    def factorise(self) -> None:
        """The per-lambda factors of the posterior (see the module docstring)."""

    @abstractmethod
    def predict(self, a_s: np.ndarray, half_sq: float) -> tuple[np.ndarray, np.ndarray]:
        """Mean, eq. (20), and latent variance, eq. (21), (K,) each, at ``a_s = a_* / l``."""


class _InputsInducing(_InducingStrategy):
    """``"inputs"``: ``s = a``, the dense form with per-point noise ``sigma^2 / Lambda_ii``;
    the kernel matrix of the window is cached (``D^1`` block once; one row/column per add)."""

    name = "inputs"

    def inducing_points(self) -> np.ndarray:
        return self.gp.training_inputs

    def _window_kernel(self) -> np.ndarray:
        """Kernel matrix of the window, oldest first (n, n)."""
        gp = self.gp
        order = np.concatenate([np.arange(gp._n1), gp._n1 + gp._ring_order()])
        return self._kfull[np.ix_(order, order)]

    def S(self) -> np.ndarray:
        kmat = self._window_kernel()
        return np.einsum("im,ki,in->kmn", kmat, self.gp.weights, kmat)

    def w(self) -> np.ndarray:
        gp = self.gp
        return (gp.weights * gp.training_targets) @ self._window_kernel()

    def fit(self, a: np.ndarray, y: np.ndarray, a_scaled: np.ndarray) -> None:
        gp = self.gp
        n1 = a.shape[0]
        cap = n1 + gp._window
        self._xs_all = np.zeros((cap, gp._dim))
        self._xs_all[:n1] = a_scaled
        self._c_all = np.zeros(cap)
        self._c_all[:n1] = gp._consts(a_scaled)
        self._y_all = np.zeros(cap)
        self._y_all[:n1] = y
        self._kfull = np.zeros((cap, cap))
        self._kfull[:n1, :n1] = se_ard(a, a, gp._hyper)

    def add(
        self,
        a: np.ndarray,  # noqa: ARG002
        a_s: np.ndarray,
        half_sq: float,
        y: float,
        slot: int,
        full: bool,
    ) -> None:
        """Store the sample in its slot and its kernel row/column."""
        gp = self.gp
        idx = gp._n1 + slot
        self._xs_all[idx] = a_s
        self._c_all[idx] = gp._log_sf2 - half_sq
        self._y_all[idx] = y
        size = gp._n1 + (gp._window if full else slot + 1)
        row = gp._kvec(self._xs_all[:size], self._c_all[:size], a_s, half_sq)
        row[idx] = gp._sf2
        self._kfull[idx, :size] = row
        self._kfull[:size, idx] = row

    def factorise(self) -> None:
        """``(Lambda^1/2 K Lambda^1/2 + sigma^2 I)`` per lambda, i.e. eqs. (20)-(23) with
        ``s = a`` (see the module docstring)."""
        gp = self.gp
        k_lam = gp._lam.size
        n = gp.n
        kmat = self._kfull[:n, :n]
        weights = np.concatenate(
            [gp._lam_n2()[:, None] * gp._d1_weights(), gp._ring_weights()], axis=1
        )  # (K, n), storage order: the diagonal of Lambda, eq. (22)
        root = np.sqrt(weights)
        yv = self._y_all[:n]
        rows = np.empty((k_lam, n, n))
        beta = np.empty((k_lam, n))
        diag = np.diag_indices(n)
        for j in range(k_lam):
            g = root[j][:, None] * kmat * root[j][None, :]
            g[diag] += gp._sigma2
            linv = _lower_inverse(_positive_definite_factor(g))
            rows[j] = linv * root[j][None, :]  # applied to k_*a gives L^-1 Lambda^1/2 k_*a
            beta[j] = root[j] * (linv.T @ (linv @ (root[j] * yv)))
        self._rows = rows.reshape(k_lam * n, n)
        self._beta = beta

    def predict(self, a_s: np.ndarray, half_sq: float) -> tuple[np.ndarray, np.ndarray]:
        gp = self.gp
        k_lam = gp._lam.size
        n = gp.n
        k = gp._kvec(self._xs_all[:n], self._c_all[:n], a_s, half_sq)
        mean = self._beta @ k  # eq. (20) with s = a
        proj = (self._rows @ k).reshape(k_lam, n)
        var = gp._sf2 - np.einsum("ij,ij->i", proj, proj)  # eq. (21) with s = a
        return mean, np.maximum(var, 0.0)


class _SparseInducing(_InducingStrategy):
    """``"fixed"`` and ``"dynamic"``: M inducing points, the accumulators ``S1, w1`` and
    ``S2, w2`` with their recursion, and the Cholesky form of the prediction. Subclasses
    choose the points (:meth:`_select`) and may change them after an add
    (:meth:`_update_inducing`)."""

    @abstractmethod
    def _select(self, a: np.ndarray, a_scaled: np.ndarray) -> np.ndarray:
        """Indices of the ``D^1`` inputs ``a`` (``a_scaled = a / l``) to start with."""

    def _update_inducing(
        self,
        a: np.ndarray,  # noqa: ARG002
        a_s: np.ndarray,  # noqa: ARG002
        half_sq: float,  # noqa: ARG002
        k: np.ndarray,  # noqa: ARG002
    ) -> bool:
        """After an add with ``k = k_s(a)``: whether the inducing set changed (here: never)."""
        return False

    def inducing_points(self) -> np.ndarray:
        return self._s.copy()

    def S(self) -> np.ndarray:
        m = self._s.shape[0]
        return self.gp._lam_n2()[:, None, None] * self._aug1[:, :m] + self._aug2[:, :m]

    def w(self) -> np.ndarray:
        m = self._s.shape[0]
        return self.gp._lam_n2()[:, None] * self._aug1[:, m] + self._aug2[:, m]

    def fit(self, a: np.ndarray, y: np.ndarray, a_scaled: np.ndarray) -> None:  # noqa: ARG002
        gp = self.gp  # (y: the accumulators read D^1's targets from the GP)
        self._since_rebuild = 0
        self._x1s = a_scaled
        self._c1 = gp._consts(a_scaled)
        self._e1 = gp._d1_weights()  # lambda^(n1-1-i), (K, n1)
        self._set_inducing(a[self._select(a, a_scaled)])

    def _set_inducing(self, s: np.ndarray) -> None:
        """Install the inducing set ``s`` (M, d): ``K_ss`` factor, batch accumulators."""
        gp = self.gp
        m, k_lam = s.shape[0], gp._lam.size
        self._s = np.array(s, dtype=float)
        self._ss = self._s * gp._inv_ell
        self._css = gp._consts(self._ss)
        kss = se_ard(self._s, self._s, gp._hyper)  # K_ss of eqs. (21) and (23)
        kss[np.diag_indices(m)] += _JITTER * gp._sf2
        self._kss_jit = kss
        self._lss_inv = _lower_inverse(_positive_definite_factor(kss))  # for K_ss^-1, eq. (21)
        # Augmented accumulators (K, M+1, M): rows :M hold S = K_sa Lambda K_as of eq. (23),
        # row M holds w = K_sa Lambda y of eq. (20).
        # D^1 block with weights lambda^(n1-1-i) (the factor lambda^(n2) is applied later).
        self._aug_k1 = np.concatenate(
            [se_ard(gp._x1, self._s, gp._hyper), gp._y1[:, None]], axis=1
        )  # (n1, M+1): [k_i, y_i]
        # eqs. (20) and (23): D^1 terms of K_sa Lambda [K_as, y]
        self._aug1 = (self._aug_k1.T[None, :, :] * self._e1[:, None, :]) @ self._aug_k1[:, :m]
        # D^2 ring: k_r and the outer products [k_r; y_r] k_r^T per slot.
        self._kbuf = np.zeros(m + 1)
        self._ring_k = np.zeros((gp._window, m))
        self._ring_kk = np.zeros((gp._window, m + 1, m))
        self._ring_kkf = self._ring_kk.reshape(gp._window, (m + 1) * m)
        n2 = gp.n2
        if n2:
            k2s = se_ard(gp._x2[:n2], self._s, gp._hyper)
            self._ring_k[:n2] = k2s
            aug_k2 = np.concatenate([k2s, gp._y2[:n2, None]], axis=1)
            self._ring_kk[:n2] = aug_k2[:, :, None] * k2s[:, None, :]
        self._aug2 = np.zeros((k_lam, m + 1, m))
        self._aug2f = self._aug2.reshape(k_lam, (m + 1) * m)
        self._rebuild_ring()
        self._const: np.ndarray | None = None

    def _rebuild_ring(self) -> None:
        """Batch ``S2 = sum_r lambda^r k_r k_r^T`` and ``w2 = sum_r lambda^r k_r y_r``."""
        gp = self.gp
        n2 = gp.n2
        if n2:  # eqs. (20) and (23): D^2 terms of K_sa Lambda [K_as, y]
            np.dot(gp._ring_weights(), self._ring_kkf[:n2], out=self._aug2f)
        else:
            self._aug2f[...] = 0.0
        self._since_rebuild = 0

    def add(
        self, a: np.ndarray, a_s: np.ndarray, half_sq: float, y: float, slot: int, full: bool
    ) -> None:
        """The O(K M^2) recursion of ``S2, w2`` (see the module docstring)."""
        gp = self.gp
        m = self._css.size
        kaug = self._kbuf  # [k_s(a); y]
        k = gp._kvec(self._ss, self._css, a_s, half_sq, out=kaug[:m])
        kaug[m] = y
        aug2f = self._aug2f
        # Recursive update of the D^2 terms of S, eq. (23), and of w, eq. (20); each D^2
        # weight of eq. (22) gains one power of lambda per add:
        aug2f *= gp._lam_col  # every D^2 sample ages by one
        if full:  # the oldest sample (age window-1, now weight lambda^window) leaves
            aug2f -= gp._lam_w_col * self._ring_kkf[slot]
        np.multiply(kaug[:, None], k[None, :], out=self._ring_kk[slot])
        self._ring_k[slot] = k
        aug2f += self._ring_kkf[slot]  # the newest enters with weight 1
        self._since_rebuild += 1
        if not self._update_inducing(a, a_s, half_sq, k) and self._since_rebuild >= REBUILD_EVERY:
            self._rebuild_ring()

    def factorise(self) -> None:
        gp = self.gp
        k_lam = gp._lam.size
        m = self._css.size
        # eq. (23): A = B_lambda^-1 = K_ss + sigma^-2 K_sa Lambda K_as (plus jitter); row m
        # carries sigma^-2 K_sa Lambda y of eq. (20).
        if gp._count >= gp._window:  # steady state: D^1 weights fixed at lambda^window
            if self._const is None:
                const = self._aug1 * (gp._lam_w * gp._inv_sigma2)[:, None, None]
                const[:, :m] += self._kss_jit
                self._const = const
            tot = self._aug2 * gp._inv_sigma2
            tot += self._const
        else:
            tot = gp._lam_n2()[:, None, None] * self._aug1
            tot += self._aug2
            tot *= gp._inv_sigma2
            tot[:, :m] += self._kss_jit
        chol = []
        u = np.empty((k_lam, m))
        for j in range(k_lam):
            factor = _positive_definite_factor(tot[j, :m])  # eq. (23): L L^T = B_lambda^-1
            chol.append(factor)
            u[j] = lapack.dtrtrs(factor, tot[j, m], lower=1)[0]  # eq. (20): L^-1 sigma^-2 w
        self._chol = chol
        self._u = u

    def predict(self, a_s: np.ndarray, half_sq: float) -> tuple[np.ndarray, np.ndarray]:
        gp = self.gp
        k_lam = gp._lam.size
        k = gp._kvec(self._ss, self._css, a_s, half_sq)
        v_ss = self._lss_inv.dot(k)
        prior = gp._sf2 - float(v_ss.dot(v_ss))  # eq. (21): k_** - k K_ss^-1 k
        mean = np.empty(k_lam)
        var = np.empty(k_lam)
        u = self._u
        for j, factor in enumerate(self._chol):
            v = lapack.dtrtrs(factor, k, lower=1)[0]  # L^-1 k
            mean[j] = v.dot(u[j])  # eq. (20)
            var[j] = prior + v.dot(v)  # eq. (21): + k B_lambda k
        return mean, np.maximum(var, 0.0, out=var)


class _FixedInducing(_SparseInducing):
    """``"fixed"``: greedy farthest-point selection on ``D^1``, kept for the whole run."""

    name = "fixed"

    def _select(self, a: np.ndarray, a_scaled: np.ndarray) -> np.ndarray:  # noqa: ARG002
        """Greedy farthest-point (max-min kernel distance) subset of the rows of
        ``a_scaled``, at most ``num_inducing``, stopping at near duplicates -> indices."""
        x_scaled, max_points, stop_corr = a_scaled, self.gp._m_max, _DUPLICATE_CORR
        n = x_scaled.shape[0]
        first = int(np.argmin(np.sum((x_scaled - x_scaled.mean(axis=0)) ** 2, axis=1)))
        chosen = [first]
        max_corr = np.zeros(n)
        idx = first
        while True:
            diff = x_scaled - x_scaled[idx]
            np.maximum(max_corr, np.exp(-0.5 * np.einsum("ij,ij->i", diff, diff)), out=max_corr)
            if len(chosen) >= max_points:
                break
            idx = int(np.argmin(max_corr))
            if max_corr[idx] >= stop_corr:
                break
            chosen.append(idx)
        return np.asarray(chosen, dtype=int)


class _DynamicInducing(_SparseInducing):
    """``"dynamic"``: selection by approximate linear dependence, on ``D^1`` in ``fit`` and
    for every new sample (append while fewer than ``num_inducing``, else replace)."""

    name = "dynamic"

    def _select(self, a: np.ndarray, a_scaled: np.ndarray) -> np.ndarray:  # noqa: ARG002
        """Greedy pivoted Cholesky of the kernel matrix of ``a``: pick the input with the
        largest Nystrom residual until all residuals are <= ``novelty * sf^2`` (at most
        ``num_inducing``) -> indices."""
        gp = self.gp
        x, max_points, tol = a, gp._m_max, gp._novelty
        kmat = se_ard(x, x, gp._hyper)
        n = x.shape[0]
        resid = np.diag(kmat).copy()
        cols = np.zeros((n, max_points))
        chosen: list[int] = []
        for j in range(min(max_points, n)):
            i = int(np.argmax(resid))
            if resid[i] <= tol * gp._sf2:
                break
            chosen.append(i)
            col = (kmat[:, i] - cols[:, :j] @ cols[i, :j]) / math.sqrt(resid[i])
            cols[:, j] = col
            resid -= col * col
            resid[chosen] = 0.0
        return np.asarray(chosen, dtype=int)

    def _update_inducing(
        self, a: np.ndarray, a_s: np.ndarray, half_sq: float, k: np.ndarray
    ) -> bool:
        """A novel ``a`` (Nystrom residual above ``novelty * sf^2``) is appended, or replaces
        the point with the lowest accumulated weight ``max_j S_j[m, m]``."""
        gp = self.gp
        v = self._lss_inv @ k
        if not gp._sf2 - float(v @ v) > gp._novelty * gp._sf2:
            return False
        if self._css.size < gp._m_max:
            self._set_inducing(np.vstack([self._s, a]))
        else:  # replace the point with the lowest accumulated weight max_j S_j[m, m]
            support = np.max(np.diagonal(self.S(), axis1=1, axis2=2), axis=0)
            self._replace_inducing(int(np.argmin(support)), a, a_s, half_sq)
        return True

    def _replace_inducing(self, idx: int, a: np.ndarray, a_s: np.ndarray, half_sq: float) -> None:
        """Inducing point ``idx`` becomes ``a``; rebuild the affected row and column of
        ``K_ss``, ``S1, w1`` and the ring (O(n M)), then ``S2, w2`` in batch."""
        gp = self.gp
        m = self._css.size
        self._s[idx] = a
        self._ss[idx] = a_s
        self._css[idx] = gp._log_sf2 - half_sq
        k_new = gp._kvec(self._ss, self._css, a_s, half_sq)
        k_new[idx] = gp._sf2
        kss = self._kss_jit
        kss[idx, :] = k_new
        kss[:, idx] = k_new
        kss[idx, idx] += _JITTER * gp._sf2
        self._lss_inv = _lower_inverse(_positive_definite_factor(kss))
        # D^1: column idx of [K_1s, y] and of S1 / entry idx of w1 (rows of S1 by symmetry).
        col1 = gp._kvec(self._x1s, self._c1, a_s, half_sq)
        self._aug_k1[:, idx] = col1
        c = (self._e1 * col1) @ self._aug_k1  # (K, M+1)
        self._aug1[:, :, idx] = c
        self._aug1[:, idx, :] = c[:, :m]
        # D^2 ring: column idx of every k_r, then row/column idx of every outer product.
        n2 = gp.n2
        if n2:
            x2s = gp._x2[:n2] * gp._inv_ell
            col2 = gp._kvec(x2s, gp._consts(x2s), a_s, half_sq)
            ring_k = self._ring_k[:n2]
            ring_k[:, idx] = col2
            self._ring_kk[:n2, :m, idx] = ring_k * col2[:, None]
            self._ring_kk[:n2, m, idx] = gp._y2[:n2] * col2
            self._ring_kk[:n2, idx, :] = col2[:, None] * ring_k
        self._rebuild_ring()
        self._const = None


_STRATEGIES: dict[str, type[_InducingStrategy]] = {
    cls.name: cls for cls in (_FixedInducing, _InputsInducing, _DynamicInducing)
}
