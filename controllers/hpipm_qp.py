"""HPIPM called directly (``native/rti_qp.c``) for the RTI QP, with the elimination of dx_0
and partial condensing split into a preparation (matrices) and a feedback (x0, vectors, IPM,
expansion) phase, as acados does. :class:`controllers.mpc.NMPC` uses it for
``qp_solver="hpipm"``; the QP is the one it gives CasADi's HPIPM interface, in HPIPM's own
stage layout, with dx_0 (fixed by ``lbx = ubx``) substituted out before the IPM sees it, as
acados' partial condensing does, and acados' initial barrier parameter
(:data:`ACADOS_MU0`).

The C wrapper and the CasADi-generated code of the QP data (the linearisation at the
iterate) are built into one library at first use, against the ``libhpipm``/``libblasfeo`` and
headers that ship inside the casadi wheel (the same libraries casadi's plugin loads), cached
by hash (:func:`auv_gym._build.build_shared`): the preparation phase runs in C from the
iterate's arrays to the condensed QP. Without a compiler :meth:`HpipmOcpQP.create` returns
None and the NMPC uses CasADi's interface.

Which BLASFEO (:mod:`controllers.blasfeo`): casadi's is BLASFEO's generic build (plain C,
4x4 kernels), portable, and the one every committed table was made with; ``"acados"`` (or
the path of another build) runs the same HPIPM on the BLASFEO of the acados extra (``make
acados``; built for AVX2 and FMA), the linear algebra acados itself uses. The QP is the
same; its floats differ by rounding (other kernels, other summation order), so closed
loops with a learner drift apart: summaries of a ``paper-sim`` episode within 1e-5 to 2e-4
relative (``docs/speed.md``).
"""

from __future__ import annotations

import ctypes
import time
from functools import cache
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from auv_gym._build import build_shared, compiler
from controllers.blasfeo import check_choice, hpipm_libraries

__all__ = ["ACADOS_MU0", "MODES", "HpipmOcpQP", "available"]

#: HPIPM's presets, in the order of its ``enum hpipm_mode``.
MODES = ("speed_abs", "speed", "balance", "robust")
#: The initial barrier parameter acados gives HPIPM whatever the preset (see
#: :meth:`HpipmOcpQP.create`).
ACADOS_MU0 = 1.0
_P = ctypes.POINTER(ctypes.c_double)


def available() -> bool:
    """Whether the wrapper can be built: a C compiler and casadi's HPIPM files."""
    root = Path(ca.__file__).resolve().parent
    return compiler() is not None and all(
        (root / name).is_file()
        for name in ("include/hpipm_d_ocp_qp.h", "libhpipm.so", "libblasfeo.so")
    )


@cache
def _load(code: str, blasfeo: str = "casadi") -> ctypes.CDLL | None:
    root = Path(ca.__file__).resolve().parent
    libs = hpipm_libraries(blasfeo)
    rpaths = [f"-Wl,-rpath,{folder}" for folder in dict.fromkeys(p.parent for p in libs)]
    flags = ("-O2", f"-I{root / 'include'}", *map(str, libs), *rpaths)
    tag = "auv_gym_rti_qp" if blasfeo == "casadi" else f"auv_gym_rti_qp_{libs[0].stem}"
    path = build_shared(code, tag, flags, fallback="CasADi's HPIPM interface")
    if path is None:
        return None
    lib = ctypes.CDLL(str(path))
    lib.rti_qp_create.restype = ctypes.c_void_p
    lib.rti_qp_create.argtypes = [ctypes.c_int] * 6 + [ctypes.c_double, _P, _P]
    lib.rti_qp_free.restype = None
    lib.rti_qp_free.argtypes = [ctypes.c_void_p]
    lib.rti_qp_prepare.restype = ctypes.c_int
    lib.rti_qp_prepare.argtypes = [ctypes.c_void_p] + [_P] * 5
    lib.rti_qp_data.restype = _P
    lib.rti_qp_data.argtypes = [ctypes.c_void_p, ctypes.c_int]
    lib.rti_qp_feedback.restype = ctypes.c_int
    lib.rti_qp_feedback.argtypes = [ctypes.c_void_p, _P, _P, _P, ctypes.POINTER(ctypes.c_int)]
    lib.rti_qp_blasfeo.restype = None
    lib.rti_qp_blasfeo.argtypes = [ctypes.c_char_p]
    return lib


def _ptr(a: np.ndarray) -> ctypes._Pointer:
    return a.ctypes.data_as(_P)


class HpipmOcpQP:
    """HPIPM OCP-QP workspace for the RTI QP of horizon ``N`` (``nx`` states, ``nu``
    controls) whose data ``prep`` computes; build with :meth:`create`.

    ``prep`` maps ``(X (nx, N+1), U (nu, N), D (nu, N), refs (nx, N+1), urefs (nu, N))`` to
    ``vec`` of ``A_k`` and ``B_k`` side by side, the gaps ``b_k``, the cost gradients ``q_k``
    (N+1 stages) and ``r_k``, and the bounds ``lbu_k``, ``ubu_k`` of ``du_k``.
    """

    def __init__(self, lib: ctypes.CDLL, handle: int, N: int, nx: int, nu: int) -> None:
        self._lib = lib
        self._s: int | None = handle  # None once freed
        self.N, self.nx, self.nu = N, nx, nu
        self._dx0 = np.zeros(nx)
        self._dx = np.zeros((N + 1, nx))
        self._du = np.zeros((N, nu))
        self._iters = ctypes.c_int(0)
        # the preparation's inputs X, U, D, refs, urefs: copied into these, whose addresses
        # are taken once (ctypes' data_as costs more than the copy)
        self._inputs = [np.zeros(shape) for shape in ((N + 1, nx), (N, nu), (N, nu))] + [
            np.zeros((N + 1, nx)),
            np.zeros((N, nu)),
        ]
        self._input_ptrs = [_ptr(a) for a in self._inputs]
        #: wall time (ms) of the last foreign call (prepare or feedback), timed around it
        self.c_ms = 0.0
        self._args = (
            handle,
            _ptr(self._dx0),
            _ptr(self._dx),
            _ptr(self._du),
            ctypes.byref(self._iters),
        )

    @classmethod
    def create(
        cls,
        prep: ca.Function,
        N: int,
        nx: int,
        nu: int,
        q_diag: np.ndarray,
        r_diag: np.ndarray,
        cond_n: int,
        mode: str,
        iter_max: int,
        mu0: float = ACADOS_MU0,
        blasfeo: str = "casadi",
    ) -> HpipmOcpQP | None:
        """Generate ``prep``'s C code, build it with the wrapper (cached), and make the
        workspace: partial condensing to ``cond_n`` stages (``N`` or more: none), HPIPM preset
        ``mode`` (:data:`MODES`), ``iter_max`` IPM iterations; constant Hessian diagonals
        ``q_diag`` ((N+1) nx) and ``r_diag`` (N nu). None when it cannot be built.

        ``mu0`` overrides the preset's initial barrier parameter (HPIPM's presets: 10, ROBUST
        100): the initial multipliers are ``mu0 / t`` for the initial slacks ``t``. The
        default, :data:`ACADOS_MU0` = 1, is acados': its HPIPM interface sets it after every
        preset (``ocp_qp_hpipm_opts_overwrite_mode_opts`` in acados/ocp_qp/ocp_qp_hpipm.c,
        v0.2.2 and master alike). With dx_0 eliminated (see ``native/rti_qp.c``), as acados'
        partial condensing eliminates it, mu0 = 1 makes the QPs of the ``paper-sim`` episode
        take 2 iterations each, acados' count (with the preset's 10: 2 or 3; without the
        elimination, 3 or 4 with 10 and 4 to 6 with 1).

        ``blasfeo`` picks the BLASFEO build HPIPM runs on (:mod:`controllers.blasfeo`); any
        but ``"casadi"`` raises RuntimeError, naming what is missing, when it cannot be
        served (:func:`controllers.blasfeo.hpipm_libraries`)."""
        check_choice("blasfeo", blasfeo)
        if not available() or prep.name() != "rti_prep_ocp":
            return None
        generator = ca.CodeGenerator("rti_prep_ocp.c", {"with_header": False})
        generator.add(prep)
        wrapper = (resources.files("controllers") / "native" / "rti_qp.c").read_text()
        version = ca.__version__  # type: ignore[attr-defined]  # casadi's stubs omit it
        lib = _load(f"/* casadi {version} */\n" + generator.dump() + "\n" + wrapper, blasfeo)
        if lib is None:
            return None
        q_diag = np.ascontiguousarray(q_diag, dtype=float)
        r_diag = np.ascontiguousarray(r_diag, dtype=float)
        handle = lib.rti_qp_create(
            N,
            nx,
            nu,
            min(int(cond_n), N),
            MODES.index(mode),
            int(iter_max),
            float(mu0),
            _ptr(q_diag),
            _ptr(r_diag),
        )
        if not handle:
            raise MemoryError("HPIPM workspace allocation failed")
        return cls(lib, handle, N, nx, nu)

    @property
    def blasfeo_features(self) -> str:
        """The instruction sets the BLASFEO in use was built for, as BLASFEO names them
        (``"AVX2 FMA"``; ``"generic"`` for its plain-C build): read through the library's
        own symbol resolution, so it names the build HPIPM really calls."""
        features = ctypes.create_string_buffer(256)
        self._lib.rti_qp_blasfeo(features)
        return features.value.decode().strip() or "generic"

    def prepare(
        self, X: np.ndarray, U: np.ndarray, D: np.ndarray, refs: np.ndarray, urefs: np.ndarray
    ) -> None:
        """The preparation phase at the iterate ``X`` (N+1, nx), ``U`` (N, nu) for the
        disturbances ``D`` (N, nu), references ``refs`` (N+1, nx) and control references
        ``urefs`` (N, nu) (row-major stage arrays = the column-major matrices ``prep``
        takes)."""
        for buffer, a in zip(self._inputs, (X, U, D, refs, urefs), strict=True):
            np.copyto(buffer, a)  # the shapes above, or an error
        start = time.perf_counter()
        flag = self._lib.rti_qp_prepare(self._s, *self._input_ptrs)
        self.c_ms = (time.perf_counter() - start) * 1e3
        if flag:
            raise RuntimeError(f"rti_prep_ocp failed ({flag})")

    def data(self) -> list[np.ndarray]:
        """Copies of the last preparation's QP data, in ``prep``'s output order."""
        N, nx, nu = self.N, self.nx, self.nu
        sizes = (N * nx * nx, N * nx * nu, N * nx, (N + 1) * nx, N * nu, N * nu, N * nu)
        return [
            np.ctypeslib.as_array(self._lib.rti_qp_data(self._s, i), shape=(n,)).copy()
            for i, n in enumerate(sizes)
        ]

    def feedback(self, dx0: np.ndarray) -> tuple[np.ndarray, np.ndarray, int, int]:
        """Solve with ``dx_0 = dx0``: ``(dx (N+1, nx), du (N, nu), status, iterations)``;
        status 0 is success (HPIPM's ``enum hpipm_status``)."""
        self._dx0[:] = dx0
        start = time.perf_counter()
        status = self._lib.rti_qp_feedback(*self._args)
        self.c_ms = (time.perf_counter() - start) * 1e3
        return self._dx.copy(), self._du.copy(), status, self._iters.value

    def __del__(self) -> None:
        if getattr(self, "_s", None):
            self._lib.rti_qp_free(self._s)
            self._s = None
