"""The plant's hydrodynamics and stepping loop compiled to C (``native/plant.c``).

The Python callback of :class:`auv_gym.plant.Plant` (:mod:`auv_gym.hydrodynamics`) runs at
every RK4 stage of every physics step (40 calls per pool control step) and, with the cable's
drag and the attitude hold's integrator between physics steps, keeps the stepping loop in
Python. The compiled twin does the same arithmetic in the same order (so the two agree to
rounding, tested per step) and runs the whole control step -- ``n`` times (cable drag,
``mj_step``, integrator), then ``mj_forward`` -- in one foreign call, with MuJoCo's passive
callback pointing at C.

It is built at first use against the headers and the ``libmujoco`` of the installed
``mujoco`` package (cached by hash in :func:`auv_gym._build.cache_dir`; the MuJoCo version is
part of the hash, so an upgrade rebuilds it). Without a C compiler the plant falls back to the
Python reference with a warning (``backend="auto"``).

Parameters, held inputs and outputs travel in one float64 array per plant whose layout,
:data:`LAYOUT`, is the single definition: the C offsets are generated from it.
"""

from __future__ import annotations

import ctypes
import warnings
from functools import cache
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from auv_gym._build import (
    PYTHON_ROUNDING_FLAGS,
    build_shared,
    c_defines,
    compiler,
    layout_slices,
)

__all__ = ["LAYOUT", "NativeStepper", "library", "offsets"]

#: Fields of the per-plant array (name, length). VERTEX_BODIES is last and sized per plant.
LAYOUT: tuple[tuple[str, int], ...] = (
    # structure
    ("DOFS", 1),
    ("THRUSTERS", 1),
    ("HAS_GAINS", 1),
    ("INTEGRAL", 1),
    ("CABLE", 1),
    ("BODY", 1),
    ("QPOS_ADR", 1),
    ("DOF_ADR", 1),
    # vehicle constants (SI units, body FRD)
    ("MASS", 1),
    ("BUOYANCY", 1),
    ("Z_B", 1),
    ("WEIGHT", 1),
    ("INERTIA", 3),
    ("M_A", 6),
    ("K", 6),
    ("D_LIN", 6),
    ("D_QUAD", 6),
    ("F_MIN", 1),
    ("F_MAX", 1),
    ("ALLOCATION", 48),
    ("PINV_ROLL", 8),
    ("PINV_PITCH", 8),
    ("GAINS", 4),  # kp_roll, kd_roll, kp_pitch, kd_pitch
    ("INTEGRATOR", 5),  # ki_roll, ki_pitch, angle_p, i_max_roll, i_max_pitch
    # cable
    ("DRAG_EVERY", 1),
    ("DRAG", 2),  # k_n, k_t
    ("ANCHOR", 3),
    ("ATTACH_SITE", 1),
    ("VERTEX_DOF0", 1),
    ("N_VERTICES", 1),  # the tether's vertex bodies (any tether: its shape; cable: drag)
    ("N_PULLS", 1),
    ("WARNINGS", 3),  # mjtWarning indices of the instabilities (Plant.step's failure)
    ("QPOS_AT", 1),  # where the qpos of the last mj_forward is kept (the array's end)
    ("FRESH", 1),  # 1 once an mj_forward has run and kept its qpos there
    ("LIMITS", 2),  # the RK4-stable speed (m/s) and body rate (rad/s): Plant.divergence
    ("PULLS", 4),  # (tendon id, far site id) of each tendon pulling on the attachment
    # inputs held over a control step
    ("WRENCH", 6),
    ("CURRENT", 3),
    ("COMMAND", 6),
    ("F_COMMAND", 8),
    ("ATT_INT", 2),
    ("PSI", 1),  # the last reported heading (in; out: the report's)
    # outputs
    ("THRUST", 8),
    ("THRUST_WRENCH", 6),
    ("SATURATED", 1),
    ("SPEED", 2),  # speed through the water (m/s), body-rate norm (rad/s): after auv_step
    ("UNSTABLE", 3),  # the WARNINGS' counts during auv_step
    ("TROUBLE", 1),  # 1 if any counted, or the speed or rate is beyond LIMITS or not finite
    # the report of auv_step and auv_forward: x8, eta, nu, the world velocity, nu_dot (29),
    # the tether's body wrench, its tension and its 4-DOF wrench [X, Y, Z, N] (11); the
    # tether's shape (3 (n + 2)) follows VERTEX_BODIES
    ("REPORT", 40),
    ("VERTEX_BODIES", 0),
)


#: The held inputs and the outputs, each contiguous in LAYOUT in this order.
INPUTS = ("WRENCH", "CURRENT", "COMMAND", "F_COMMAND", "ATT_INT", "PSI")
OUTPUTS = ("THRUST", "THRUST_WRENCH", "SATURATED", "SPEED", "UNSTABLE", "TROUBLE", "REPORT")


@cache
def offsets() -> dict[str, slice]:
    """Slice of each :data:`LAYOUT` field in the array (VERTEX_BODIES: to the end)."""
    # Plant._native_call writes the inputs and reads the outputs as one block each
    return layout_slices(LAYOUT, contiguous=(INPUTS, OUTPUTS))


def _source() -> str:
    header = c_defines("P_", offsets())
    header += f"/* mujoco {mujoco.__version__} */\n"
    code = (resources.files("auv_gym") / "native" / "plant.c").read_text()
    return header + code


@cache
def library() -> ctypes.CDLL | None:
    """The compiled library (built at first use), or None when it cannot be built."""
    if compiler() is None:
        warnings.warn(
            "no C compiler (gcc or cc) on PATH: the plant uses the Python hydrodynamics "
            "(the same physics, several times slower)",
            RuntimeWarning,
            stacklevel=3,
        )
        return None
    root = Path(mujoco.__file__).resolve().parent
    libs = sorted(root.glob("libmujoco.so*")) or sorted(root.glob("libmujoco*.dylib"))
    if not libs:
        return None
    flags = (
        *PYTHON_ROUNDING_FLAGS,
        f"-I{root / 'include'}",
        str(libs[0]),
        f"-Wl,-rpath,{root}",
    )
    path = build_shared(_source(), "auv_gym_plant", flags, fallback="the Python hydrodynamics")
    if path is None:
        return None
    lib = ctypes.CDLL(str(path))
    for name in ("auv_step", "auv_forward"):
        getattr(lib, name).restype = None
    lib.auv_step.argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_int]
    lib.auv_forward.argtypes = [ctypes.c_void_p] * 3
    return lib


class NativeStepper:
    """One plant's array and foreign calls; ``par`` is filled by the plant (see LAYOUT)."""

    def __init__(
        self,
        lib: ctypes.CDLL,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        n_vertices: int,
        tether: bool = False,
    ) -> None:
        # VERTEX_BODIES, then a tether's shape (anchor, n vertices, attachment: 3 each), then
        # the qpos of the last mj_forward
        self.shape_at = offsets()["VERTEX_BODIES"].start + n_vertices
        qpos_at = self.shape_at + (3 * (n_vertices + 2) if tether else 0)
        at = offsets()
        self.psi_at = at["PSI"].start
        self.report = at["REPORT"]
        self.inputs = slice(at["WRENCH"].start, at["PSI"].stop)
        self.outputs = slice(at["THRUST"].start, at["SATURATED"].stop)
        self.trouble_at = at["TROUBLE"].start
        # Plant.report: one copy of THRUST .. REPORT (.. the shape), then views of its fields
        first, r = at["THRUST"].start, at["REPORT"].start - at["THRUST"].start
        self.report_block = slice(first, qpos_at if tether else at["REPORT"].stop)
        fields = [(r, 8), (r + 8, 6), (r + 14, 6), (r + 23, 6), (r + 20, 3)]  # (start, size)
        self.report_views = [slice(a, a + n) for a, n in fields]
        self.report_tail = [slice(0, 8), slice(8, 14), slice(r + 8, r + 23)]
        self.report_tether = (slice(r + 29, r + 35), r + 35, slice(self.shape_at - first, None))
        self.report_tether_4dof = slice(r + 36, r + 40)
        self.status = slice(at["SPEED"].start, at["UNSTABLE"].stop)
        self.saturated_at = at["SATURATED"].start
        self.att_int = at["ATT_INT"]
        self.par = np.zeros(qpos_at + model.nq)
        self.par[at["QPOS_AT"]] = qpos_at
        self._lib = lib
        self._ptrs = (
            ctypes.c_void_p(model._address),
            ctypes.c_void_p(data._address),
            ctypes.c_void_p(self.par.ctypes.data),
        )
        self._keep = (model, data)  # the pointers stay valid while these live

    def step(self, n: int) -> None:
        """``n`` physics steps, then ``mj_forward``."""
        self._lib.auv_step(*self._ptrs, n)

    def forward(self) -> None:
        """``mj_forward`` with the hydrodynamics."""
        self._lib.auv_forward(*self._ptrs)
