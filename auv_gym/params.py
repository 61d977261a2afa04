"""Vehicle parameters of the BlueROV2 Heavy: the one source of truth for plant and controllers.

Sign convention (Fossen, SNAME): hydrodynamic derivatives are negative, e.g. the surge damping
force is ``(X_u + X_uc |u|) u`` and the added mass in surge is ``-X_udot``. Frames: body FRD
(x forward, y starboard, z down) with its origin at the centre of gravity (CG); world NED.

Two published parameter sets are provided:

* :data:`TABLE_I` -- the paper's Table I, with the unrounded values the authors ran where the
  table rounds (see ``docs/authors-implementation.md``): buoyancy
  ``1026 * 0.0115 * g = 115.87 N`` against the weight ``m g`` (so ``V_sub = 0.0115 m^3`` of sea
  water and the vehicle is about 3.9 N positively buoyant), ``Izz = 0.245``,
  ``X_uc = -34.96``, ``Z_wc = -74.23`` and ``g = 9.82``. Table I has no roll/pitch data; the
  6-DOF mode borrows those entries (and the 1 cm CB-above-CG offset) from von Benzon et al.
* :data:`VON_BENZON_2022` -- von Benzon, Sorensen, Uth, Jouffroy, Liniger, Pedersen,
  "An Open-Source Benchmark Simulator: Control of a BlueROV2 Underwater Robot",
  J. Mar. Sci. Eng. 2022, 10, 1898, Table A1 (fresh water, rho = 1000 kg/m^3). Use it as the
  plant with :data:`TABLE_I` in the controller for model-mismatch studies.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["PARAMETER_SETS", "TABLE_I", "VON_BENZON_2022", "VehicleParams", "get_params"]


@dataclass(frozen=True)
class VehicleParams:
    """Rigid-body, added-mass, damping and hydrostatic parameters (SI units).

    Attributes (all in the body frame at the CG):
        m: mass (kg).  Ixx, Iyy, Izz: principal moments of inertia (kg m^2).
        X_udot ... N_rdot: added-mass derivatives (kg, kg m^2), negative.
        X_u ... N_r: linear damping (N s/m, N m s/rad), negative or zero.
        X_uc ... N_rc: quadratic damping (N s^2/m^2, N m s^2/rad^2), negative or zero.
        V_sub: displaced volume (m^3).  rho: water density (kg/m^3).  g: gravity (m/s^2).
        z_b: z coordinate of the centre of buoyancy in body FRD (m); negative = above the CG.
        name: short identifier.  source: citation.
    """

    m: float
    Ixx: float
    Iyy: float
    Izz: float
    X_udot: float
    Y_vdot: float
    Z_wdot: float
    K_pdot: float
    M_qdot: float
    N_rdot: float
    X_u: float
    Y_v: float
    Z_w: float
    K_p: float
    M_q: float
    N_r: float
    X_uc: float
    Y_vc: float
    Z_wc: float
    K_pc: float
    M_qc: float
    N_rc: float
    V_sub: float
    rho: float
    g: float
    z_b: float
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.type == "float" and not math.isfinite(value):
                raise ValueError(f"VehicleParams.{f.name} must be finite, got {value!r}")
        for name in ("m", "Ixx", "Iyy", "Izz", "rho", "g", "V_sub"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"VehicleParams.{name} must be positive")
        for name in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot"):
            if getattr(self, name) > 0.0:
                raise ValueError(f"VehicleParams.{name} (added mass) must be <= 0 (SNAME sign)")

    # ------------------------------------------------------------------ derived
    @property
    def weight(self) -> float:
        """Gravity force ``m g`` (N), acting down (+z in NED) at the CG."""
        return self.m * self.g

    @property
    def buoyancy(self) -> float:
        """Buoyancy force ``rho V_sub g`` (N), acting up (-z in NED) at the centre of buoyancy."""
        return self.rho * self.V_sub * self.g

    @property
    def M_RB(self) -> np.ndarray:
        """Rigid-body inertia matrix (6, 6) about the CG -- ``diag(m, m, m, Ixx, Iyy, Izz)``."""
        return np.diag([self.m, self.m, self.m, self.Ixx, self.Iyy, self.Izz])

    @property
    def M_A(self) -> np.ndarray:
        """Added-mass matrix (6, 6), diagonal, positive -- ``-diag(X_udot, ..., N_rdot)``."""
        return -np.diag(
            [self.X_udot, self.Y_vdot, self.Z_wdot, self.K_pdot, self.M_qdot, self.N_rdot]
        )

    @property
    def linear_damping(self) -> np.ndarray:
        """Linear damping coefficients (6,) ``[X_u, Y_v, Z_w, K_p, M_q, N_r]`` (negative)."""
        return np.array([self.X_u, self.Y_v, self.Z_w, self.K_p, self.M_q, self.N_r])

    @property
    def quadratic_damping(self) -> np.ndarray:
        """Quadratic damping coefficients (6,) ``[X_uc, ..., N_rc]`` (negative)."""
        return np.array([self.X_uc, self.Y_vc, self.Z_wc, self.K_pc, self.M_qc, self.N_rc])

    @property
    def mass_4dof(self) -> np.ndarray:
        """Total (rigid + added) inertia (4,) of the 4-DOF model ``[m - X_udot, m - Y_vdot,
        m - Z_wdot, Izz - N_rdot]`` (kg, kg, kg, kg m^2); divides ``Delta`` into m/s^2."""
        return np.array(
            [
                self.m - self.X_udot,
                self.m - self.Y_vdot,
                self.m - self.Z_wdot,
                self.Izz - self.N_rdot,
            ]
        )

    def replace(self, **changes: Any) -> VehicleParams:
        """A copy with some fields changed, each keyword a field's name with a value of that
        field's type (a float; a str for ``name`` and ``source``); unknown names raise
        ``TypeError``."""
        return dataclasses.replace(self, **changes)


# Roll/pitch entries and the CB offset, shared by both presets (von Benzon et al. 2022, A1).
_ROLL_PITCH = dict(
    Ixx=0.26,
    Iyy=0.23,
    K_pdot=-0.189,
    M_qdot=-0.135,
    K_p=0.0,
    M_q=-0.8,
    K_pc=-1.19,
    M_qc=-0.47,
    z_b=-0.01,
)

TABLE_I = VehicleParams(
    m=11.4,
    Izz=0.245,
    X_udot=-2.6,
    Y_vdot=-18.5,
    Z_wdot=-13.3,
    N_rdot=-0.28,
    X_u=-0.09,
    Y_v=-0.26,
    Z_w=-0.19,
    N_r=-4.64,
    X_uc=-34.96,
    Y_vc=-103.25,
    Z_wc=-74.23,
    N_rc=-0.43,
    V_sub=0.0115,
    rho=1026.0,
    g=9.82,
    name="table_i",
    source="Paper Table I with the authors' unrounded values; roll/pitch from von Benzon 2022",
    **_ROLL_PITCH,
)

VON_BENZON_2022 = VehicleParams(
    m=13.5,
    Izz=0.37,
    X_udot=-6.36,
    Y_vdot=-7.12,
    Z_wdot=-18.68,
    N_rdot=-0.222,
    X_u=-13.7,
    Y_v=0.0,
    Z_w=-33.0,
    N_r=0.0,
    X_uc=-141.0,
    Y_vc=-217.0,
    Z_wc=-190.0,
    N_rc=-1.5,
    V_sub=0.0134,
    rho=1000.0,
    g=9.81,
    name="von_benzon_2022",
    source="von Benzon et al., J. Mar. Sci. Eng. 2022, 10, 1898, Table A1",
    **_ROLL_PITCH,
)

#: Registry of the published parameter sets by name.
PARAMETER_SETS: dict[str, VehicleParams] = {p.name: p for p in (TABLE_I, VON_BENZON_2022)}


def get_params(params: str | VehicleParams) -> VehicleParams:
    """Resolve a parameter-set name (see :data:`PARAMETER_SETS`) or pass a dataclass through."""
    if isinstance(params, VehicleParams):
        return params
    try:
        return PARAMETER_SETS[params]
    except (KeyError, TypeError):
        valid = ", ".join(sorted(PARAMETER_SETS))
        raise ValueError(f"unknown parameter set {params!r}; valid names: {valid}") from None
