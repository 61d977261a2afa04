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
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from auv_gym._build import (
    PYTHON_ROUNDING_FLAGS,
    build_shared,
    c_defines,
    compiler,
    layout_slices,
)
from auv_gym.stepping import UNSTABLE_WARNINGS, Report, unstable_message

if TYPE_CHECKING:
    from auv_gym.plant import Plant

__all__ = ["LAYOUT", "CompiledStepping", "NativeStepper", "library", "offsets", "plant_constants"]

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
    # CompiledStepping._call writes the inputs and reads the outputs as one block each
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


#: LAYOUT fields the C writes or the stepper sets, not the plant's constants.
_NOT_CONSTANTS = {*INPUTS, *OUTPUTS, "QPOS_AT", "FRESH", "VERTEX_BODIES"}
#: LAYOUT fields only some plants have: the attitude hold's, any tether's, a cable's.
_OPTIONAL = {
    "hold": {"GAINS", "INTEGRATOR"},
    "tether": {"ANCHOR", "ATTACH_SITE", "N_VERTICES", "N_PULLS", "PULLS"},
    "cable": {"DRAG_EVERY", "DRAG", "VERTEX_DOF0"},
}


def plant_constants(plant: Plant) -> dict[str, Any]:
    """The values of :data:`LAYOUT`'s constant fields for ``plant`` (structure, vehicle
    constants, thruster geometry, the hold's gains, a tether's shape and a cable's drag):
    the fill-in of the layout, next to it.

    Raises:
        RuntimeError: a constant field of :data:`LAYOUT` this does not set for a plant that
            has it (a field left out would silently stay 0.0 in C).
    """
    from auv_gym.thrusters import ALLOCATION, ALLOCATION_PINV

    t, hold, c = plant._tether, plant.attitude_hold, plant._coefficients
    fields: dict[str, Any] = {
        "DOFS": plant.dofs,
        "THRUSTERS": plant.thrusters,
        "HAS_GAINS": plant._gains is not None,
        "INTEGRAL": plant._integral,
        "CABLE": plant._cable,
        "BODY": plant._rov,
        "QPOS_ADR": plant._qpos_adr,
        "DOF_ADR": plant._dof_adr,
        "MASS": c.mass,
        "BUOYANCY": c.buoyancy,
        "Z_B": c.z_b,
        "WEIGHT": c.weight,
        "INERTIA": c.inertia,
        "M_A": c.m_a,
        "K": c.k,
        "D_LIN": c.d_lin,
        "D_QUAD": c.d_quad,
        "F_MIN": plant._f_min,
        "F_MAX": plant._f_max,
        "ALLOCATION": ALLOCATION.ravel(),  # row-major (6, 8)
        "PINV_ROLL": ALLOCATION_PINV[:, 3],
        "PINV_PITCH": ALLOCATION_PINV[:, 4],
        "WARNINGS": [int(w) for w in UNSTABLE_WARNINGS],
        "LIMITS": [plant._v_limit, plant._w_limit],
    }
    if plant._gains is not None:
        fields["GAINS"] = plant._gains
    if hold is not None:
        fields["INTEGRATOR"] = (
            hold.ki_roll,
            hold.ki_pitch,
            hold.angle_p,
            hold.i_max_roll,
            hold.i_max_pitch,
        )
    if t is not None:  # its shape and pull (auv_report)
        fields |= {
            "ANCHOR": t.spec.anchor,
            "ATTACH_SITE": t.attach_site,
            "N_VERTICES": len(t.vertex_bodies),
            "N_PULLS": len(t.pulls),
            "PULLS": [i for pull in t.pulls for i in pull] + [0] * (4 - 2 * len(t.pulls)),
        }
    if plant._cable:  # its drag
        assert t is not None  # a cable is a tether
        fields |= {
            "DRAG_EVERY": plant._drag_every,
            "DRAG": t.drag,
            "VERTEX_DOF0": t.vertex_dofs.start,
        }
    has = {"hold": hold is not None, "tether": t is not None, "cable": plant._cable}
    absent = set().union(*(names for kind, names in _OPTIONAL.items() if not has[kind]))
    missing = {name for name, _ in LAYOUT} - _NOT_CONSTANTS - absent - set(fields)
    if missing:
        raise RuntimeError(f"native_plant.plant_constants sets no value for {sorted(missing)}")
    return fields


class CompiledStepping:
    """The compiled twin of :class:`auv_gym.plant.PythonStepping`: the plant's constants in
    a :class:`NativeStepper`'s array (:func:`plant_constants`), the held inputs handed over
    and the outputs read back at each call, the report read from the array.

    Args:
        lib: the compiled library (:func:`library`).
        plant: the plant it steps.
    """

    backend = "native"

    def __init__(self, lib: ctypes.CDLL, plant: Plant) -> None:
        self.plant = plant
        t = plant._tether
        n_vertices = len(t.vertex_bodies) if t is not None else 0
        self.native = NativeStepper(lib, plant.model, plant.data, n_vertices, tether=t is not None)
        at = offsets()
        for name, value in plant_constants(plant).items():
            self.native.par[at[name]] = value
        if n_vertices:  # VERTEX_BODIES runs to the shape's points
            assert t is not None
            self.native.par[at["VERTEX_BODIES"].start : self.native.shape_at] = t.vertex_bodies

    def set_damping(self, d_lin: list[float]) -> None:
        """The plant's new linear damping (6,) into the array."""
        self.native.par[offsets()["D_LIN"]] = d_lin

    def _call(self, n_substeps: int | None) -> None:
        """Hand the held inputs over, run ``n_substeps`` physics steps and ``mj_forward``
        (None: only ``mj_forward``), and read the outputs back into the plant."""
        p, native = self.plant, self.native
        par = native.par
        # WRENCH, CURRENT, COMMAND, F_COMMAND, ATT_INT, PSI are contiguous (one assignment)
        par[native.inputs] = [
            *p._wrench,
            *p._current,
            *p._command,
            *p._f_command,
            *p.attitude_integral,
            p._psi,  # the report's heading branch
        ]
        if n_substeps is None:
            par[native.saturated_at] = p.saturated_stages  # the step zeroes it itself
            native.forward()
        else:
            native.step(n_substeps)
        if p.thrusters:  # THRUST, THRUST_WRENCH, SATURATED are contiguous too
            out = par[native.outputs].tolist()
            p.thrust, p.thrust_wrench = out[:8], out[8:14]
            p.saturated_stages = int(out[14])
        if p._integral:
            p.attitude_integral = par[native.att_int].tolist()

    def step(self, n_substeps: int) -> str | None:
        """:meth:`auv_gym.plant.PythonStepping.step` in C: the C counts the warnings and
        computes the speed and rate the failure test reads."""
        self._call(n_substeps)
        native = self.native
        if not native.par[native.trouble_at]:  # nothing counted, speed and rate inside
            return None
        speed, rate, *counts = native.par[native.status].tolist()
        bad = [name for (name, _), n in zip(self.plant._unstable, counts, strict=True) if n]
        return unstable_message(bad) if bad else self.plant._beyond_limits(speed, rate)

    def forward(self) -> None:
        """``mj_forward`` with the hydrodynamics, in C."""
        self._call(None)

    def report(self) -> Report:
        """:meth:`auv_gym.plant.Plant.report` from the array (computed inside the C call)."""
        native = self.native
        par = native.par
        self.plant._psi = par[native.psi_at].item()
        block = par[native.report_block].copy()
        x8, eta, nu, nu_dot, v_world = [block[s] for s in native.report_views]
        thrust, thrust_wrench, truth = [block[s] for s in native.report_tail]
        if self.plant._tether is None:
            wrench, tension, shape, wrench4 = np.zeros(6), 0.0, np.zeros((0, 3)), np.zeros(4)
        else:
            at_wrench, at_tension, at_shape = native.report_tether
            wrench, tension = block[at_wrench], block[at_tension].item()
            shape = block[at_shape].reshape(-1, 3)
            wrench4 = block[native.report_tether_4dof]
        return Report(
            x8,
            eta,
            nu,
            nu_dot,
            v_world,
            wrench,
            tension,
            shape,
            wrench4,
            thrust,
            thrust_wrench,
            truth,
        )
