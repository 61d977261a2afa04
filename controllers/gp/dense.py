"""Dense (exact) GP of GP-MPC (paper ref. [14], Section V-A), one output.

The training set is ``D = D^1 ∪ D^2``, the data set of eq. (13): a static block ``D^1`` set by
:meth:`DenseGP.fit` and a FIFO ``D^2`` of at most ``window`` recent samples fed by
:meth:`DenseGP.add`. Points are stored in the order ``[D^1, D^2 oldest .. newest]``.

The posterior at a test input ``a_*`` is that of eqs. (18) and (19)::

    mu_*    = k_*a (K_aa + sn^2 I)^-1 y                 # eq. (18)
    Sigma_* = k_** - k_*a (K_aa + sn^2 I)^-1 k_a*        # eq. (19), latent f (noise-free)

with the SE-ARD kernel of eq. (16) (:func:`controllers.gp.kernels.se_ard`). Instead of
refactorising ``K_y = K_aa + (sn^2 + jitter) I`` after every sample, a lower Cholesky factor
``L`` (``L L^T = K_y``), ``z = L^-1 y`` and ``alpha = K_y^-1 y = L^-T z`` are updated:

* appending a point is a rank-1 extension of ``L`` (one triangular solve, O(n^2));
* removing the oldest ``D^2`` point, which sits at row/column ``p = n1`` just after the
  ``D^1`` block, deletes a row/column from the middle of ``L``: with
  ``L = [[L11, 0, 0], [l21^T, l22, 0], [L31, l32, L33]]`` the factor of the reduced matrix is
  ``[[L11, 0], [L31, L33']]`` where ``L33' L33'^T = L33 L33^T + l32 l32^T`` — a rank-1
  Cholesky *update* of the trailing block (:func:`chol_update`, always well posed), O(n^2).

If an incremental update breaks down numerically (non-positive pivot, non-finite entries) the
factor is rebuilt from scratch (the jitter is raised tenfold only while that factorisation
fails).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_triangular

from auv_gym._validation import finite_array, integer
from controllers.gp.kernels import SEHyper, se_ard

__all__ = ["DenseGP", "chol_update"]

JITTER = 1e-10
"""Diagonal jitter added to ``K_aa + sn^2 I`` (same as :mod:`controllers.gp.kernels`)."""


def chol_update(
    lower: np.ndarray, x: np.ndarray, z: np.ndarray | None = None, zeta: float = 0.0
) -> None:
    """In-place rank-1 update of a lower Cholesky factor: ``L' L'^T = L L^T + x x^T``.

    Givens form of the classical ``cholupdate`` recursion: for k = 0..m-1 the pair
    (column k of ``L``, ``x``) is rotated by ``c = L_kk / r``, ``s = x_k / r``,
    ``r = hypot(L_kk, x_k)``, which zeroes ``x_k`` and sets ``L'_kk = r > 0``. One column per
    step, vectorised over the rows below the diagonal; O(m^2) for an (m, m) factor, and
    unconditionally stable (an *update*, never a downdate). Since ``[L' 0] = [L x] Q`` with
    ``Q`` orthogonal, applying the same rotations to ``[z; zeta]`` gives ``z'`` with
    ``L' z' = L z + x zeta`` — used to update ``z = L^-1 y`` without a solve.

    ``lower`` is overwritten with ``L'``; ``x`` is workspace (destroyed); ``z`` (optional) is
    overwritten with ``z'``.
    """
    m = x.shape[0]
    diag = lower.diagonal().tolist()  # L_kk is untouched until step k
    for k in range(m):
        lkk = diag[k]
        xk = float(x[k])
        r = math.hypot(lkk, xk)
        c = lkk / r
        s = xk / r
        lower[k, k] = r
        if z is not None:
            zk = float(z[k])
            z[k] = c * zk + s * zeta
            zeta = c * zeta - s * zk
        if k + 1 < m:
            col = lower[k + 1 :, k]
            tail = x[k + 1 :]
            # col' = c col + s tail; tail' = c tail - s col = (tail - s col') / c
            col *= c
            col += s * tail
            tail -= s * col
            tail *= 1.0 / c


def _as_inputs(name: str, value: np.ndarray, dim: int, allow_1d: bool) -> np.ndarray:
    """Validate inputs of shape (n, dim) (or (dim,) if ``allow_1d``) -> float (n, dim)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real array: {exc}") from exc
    if allow_1d and arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != dim:
        want = f"(m, {dim}) or ({dim},)" if allow_1d else f"(n, {dim})"
        raise ValueError(f"{name} must have shape {want}, got {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN/inf)")
    return arr


class DenseGP:
    """Exact GP posterior, eqs. (18) and (19), on ``D^1 ∪ D^2`` with incremental Cholesky
    updates.

    ``D^1`` is the static set given to :meth:`fit`; ``D^2`` is a FIFO of at most ``window``
    samples fed by :meth:`add` (when full, its oldest sample leaves; ``D^1`` stays).
    Hyperparameters ``hyper`` of eq. (16) are fixed; obtain them with
    :func:`controllers.gp.kernels.fit_hyperparameters`, eq. (17). Before :meth:`fit` the GP
    has an empty ``D^1`` and works as a pure sliding-window GP; with no data at all
    :meth:`predict` returns the prior (mean 0, variance ``sf^2``).
    """

    def __init__(self, hyper: SEHyper, window: int = 10) -> None:
        self._dim = hyper.checked_lengthscales().size
        window = integer("window", window, 1)
        self._hyper = hyper
        self._window = int(window)
        self._sf2 = float(hyper.signal_std) ** 2
        self._noise = float(hyper.noise_std) ** 2
        self.refactorisations = 0
        """Number of from-scratch refactorisations forced by a failed incremental update."""
        self._allocate(0)

    # ------------------------------------------------------------------ state
    def _allocate(self, n1: int) -> None:
        cap = n1 + self._window
        self._n1 = n1
        self._n = 0
        self._a = np.zeros((cap, self._dim))  # inputs a_i of the data set, eq. (13)
        self._y = np.zeros(cap)  # targets y_i of eq. (13)
        # Lower Cholesky factor of K_y in [:n, :n]; the unused part is the identity, so the
        # whole (contiguous) buffer is non-singular and a forward/back substitution with a
        # zero-padded right-hand side returns the exact [:n] solution (no slice copies).
        self._l = np.eye(cap)
        self._z = np.zeros(cap)  # z = L^-1 y
        self._alpha = np.zeros(cap)  # alpha = K_y^-1 y = L^-T z, zero-padded
        self._jitter = JITTER

    @property
    def hyper(self) -> SEHyper:
        """Kernel hyperparameters of eq. (16)."""
        return self._hyper

    @property
    def window(self) -> int:
        """Capacity of the FIFO ``D^2``."""
        return self._window

    @property
    def n(self) -> int:
        """Current number of training points ``|D^1| + |D^2|``."""
        return self._n

    @property
    def n1(self) -> int:
        """Size of the static set ``D^1``."""
        return self._n1

    @property
    def n2(self) -> int:
        """Current size of the FIFO ``D^2``."""
        return self._n - self._n1

    @property
    def jitter(self) -> float:
        """Diagonal jitter currently added to ``K_aa + sn^2 I`` (1e-10 unless raised)."""
        return self._jitter

    @property
    def inputs(self) -> np.ndarray:
        """Training inputs (n, d), ordered ``[D^1, D^2 oldest .. newest]`` (copy)."""
        return self._a[: self._n].copy()

    @property
    def targets(self) -> np.ndarray:
        """Training targets (n,), same order as :attr:`inputs` (copy)."""
        return self._y[: self._n].copy()

    @property
    def cholesky(self) -> np.ndarray:
        """Lower factor ``L`` with ``L L^T = K_aa + (sn^2 + jitter) I`` (copy)."""
        return self._l[: self._n, : self._n].copy()

    @property
    def alpha(self) -> np.ndarray:
        """``alpha = (K_aa + sn^2 I)^-1 y``, the weights of eq. (18) (copy)."""
        return self._alpha[: self._n].copy()

    # ------------------------------------------------------------------ data
    def fit(self, a: np.ndarray, y: np.ndarray) -> None:
        """Set the static set ``D^1`` to ``a`` (n1, d), ``y`` (n1,); ``D^2`` is emptied.

        Factorises ``K_aa + sn^2 I`` from scratch (O(n1^3)).
        """
        a = _as_inputs("a", a, self._dim, allow_1d=False)
        y = finite_array("y", y, (a.shape[0],))
        n1 = a.shape[0]
        self._allocate(n1)
        self._a[:n1] = a
        self._y[:n1] = y
        self._n = n1
        self._refactorise(count=False)

    def add(self, a: np.ndarray, y: float) -> None:
        """Append the sample ``(a, y)`` (``a`` of shape (d,) or (1, d)) to ``D^2``.

        When ``D^2`` already holds ``window`` samples, its oldest sample (row ``n1``) is
        removed first by a Cholesky row/column deletion; the new point is then appended by a
        rank-1 extension. O(n^2) in total.
        """
        a = _as_inputs("a", a, self._dim, allow_1d=True)
        if a.shape[0] != 1:
            raise ValueError(f"a must be a single input of shape ({self._dim},), got {np.shape(a)}")
        if np.ndim(y) != 0:
            raise ValueError(f"y must be a scalar, got shape {np.shape(y)}")
        try:
            y = float(y)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"y must be a real scalar: {exc}") from exc
        if not math.isfinite(y):
            raise ValueError("y must be finite (no NaN/inf)")
        ok = True
        if self.n2 >= self._window:
            ok = self._delete(self._n1)
        if ok:
            ok = self._append(a[0], y)
        else:  # factor already invalid: just store the point, then rebuild
            self._a[self._n] = a[0]
            self._y[self._n] = y
            self._n += 1
        if not ok:
            self._refactorise(count=True)
        else:
            self._update_alpha()

    def _append(self, a: np.ndarray, y: float) -> bool:
        """Rank-1 extension of ``L`` by the point ``(a, y)``; False if it broke down."""
        n = self._n
        self._a[n] = a
        self._y[n] = y
        self._n = n + 1
        diag = self._sf2 + self._noise + self._jitter  # k(a, a) + sn^2 + jitter, eq. (15)
        if n == 0:
            d2 = diag
            v = np.zeros(0)
        else:
            k = np.zeros(self._y.shape[0])
            k[:n] = se_ard(self._a[:n], a[None, :], self._hyper)[:, 0]  # k_a,a_new, eq. (16)
            v = self._solve(k)[:n]  # L^-1 k (rows >= n of the buffer are the identity)
            d2 = diag - float(v @ v)
        if not (math.isfinite(d2) and d2 > 0.0):
            return False
        lnn = math.sqrt(d2)
        self._l[n, :n] = v
        self._l[n, n] = lnn
        self._z[n] = (y - float(v @ self._z[:n])) / lnn
        return True

    def _delete(self, p: int) -> bool:
        """Remove training point ``p`` from the data, ``L`` and ``z`` in O(n^2).

        With ``L = [[L11, 0, 0], [l21^T, l22, 0], [L31, l32, L33]]`` (row/column ``p`` in
        the middle), the reduced factor is ``[[L11, 0], [L31, L33']]`` with
        ``L33' L33'^T = L33 L33^T + l32 l32^T`` (:func:`chol_update`); ``z1`` is unchanged
        and ``L33' z3' = y3 - L31 z1 = L33 z3 + l32 z2`` comes from the same rotations.
        Rows/columns after ``p`` then shift up by one. False if the result is not finite.
        """
        n = self._n
        lo = self._l
        x = lo[p + 1 : n, p].copy()  # l32
        l33 = lo[p + 1 : n, p + 1 : n]  # view, updated in place
        z3 = self._z[p + 1 : n]  # view, rotated in place
        chol_update(l33, x, z3, float(self._z[p]))
        lo[p : n - 1, :p] = lo[p + 1 : n, :p]  # L31 moves up one row
        lo[p : n - 1, p : n - 1] = l33  # L33' moves up-left (overlap: numpy buffers it)
        lo[n - 1, :n] = 0.0
        lo[:n, n - 1] = 0.0
        lo[n - 1, n - 1] = 1.0  # identity padding
        self._z[p : n - 1] = self._z[p + 1 : n]
        self._z[n - 1] = 0.0
        self._a[p : n - 1] = self._a[p + 1 : n]
        self._y[p : n - 1] = self._y[p + 1 : n]
        self._n = n - 1
        return bool(
            np.all(np.isfinite(lo.diagonal()[p : n - 1]))
            and np.all(np.isfinite(self._z[p : n - 1]))
        )

    def _refactorise(self, count: bool) -> None:
        """Rebuild ``L``, ``z``, ``alpha`` from the stored data; jitter x10 until PD."""
        if count:
            self.refactorisations += 1
        n = self._n
        a = self._a[:n]
        k = se_ard(a, a, self._hyper) if n else np.zeros((0, 0))
        eye = np.eye(n)
        for _ in range(12):
            try:
                # K_aa + sn^2 I, the y-block of eq. (15), factorised for eqs. (18)-(19)
                factor = np.linalg.cholesky(k + (self._noise + self._jitter) * eye)
            except np.linalg.LinAlgError:
                factor = None
            if factor is not None and np.all(np.isfinite(factor)):
                break
            self._jitter *= 10.0
        else:
            raise np.linalg.LinAlgError("K_aa + sn^2 I is not positive definite")
        self._l[:] = np.eye(self._l.shape[0])
        self._l[:n, :n] = factor
        self._z[:] = 0.0
        self._z[:n] = self._y[:n]
        self._z[:] = self._solve(self._z)
        self._update_alpha()

    def _solve(self, b: np.ndarray, trans: str = "N") -> np.ndarray:
        """``L^-1 b`` (or ``L^-T b``) on the whole padded buffer; ``b`` zero beyond ``n``."""
        return solve_triangular(self._l, b, lower=True, trans=trans, check_finite=False)

    def _update_alpha(self) -> None:
        self._alpha = self._solve(self._z, trans="T")  # alpha = L^-T z = K_y^-1 y, eq. (18)

    # ------------------------------------------------------------------ posterior
    def predict(self, a_star: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean, eq. (18), and latent (noise-free) variance of ``f``, eq. (19).

        ``a_star`` of shape (m, d) or (d,) -> ``(mean (m,), var (m,))``; the variance is
        clipped at 0 against round-off.
        """
        a_star = _as_inputs("a_star", a_star, self._dim, allow_1d=True)
        m = a_star.shape[0]
        n = self._n
        if n == 0:
            return np.zeros(m), np.full(m, self._sf2)
        cap = self._y.shape[0]
        k_star = se_ard(self._a[:n], a_star, self._hyper)  # k_a* (n, m) of eq. (15)
        if n < cap:
            k_star = np.concatenate([k_star, np.zeros((cap - n, m))])
        mean = k_star.T @ self._alpha  # eq. (18)
        v = self._solve(k_star)  # L^-1 k_a*, zero beyond n
        var = self._sf2 - np.einsum("ij,ij->j", v, v)  # eq. (19), k_** = sf^2
        return mean, np.maximum(var, 0.0)
