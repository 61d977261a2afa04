"""The physical tethers: their geometry and physics (specs), and the disturbances that carry them.

A tether is not a force computed per step: the MuJoCo plant builds it into the model
(:mod:`auv_gym.scene`) from its spec -- the spring chain :class:`TetherSpec` or the real
cable :class:`CableSpec` -- and its pull on the vehicle is then part of the simulation. The
disturbances :class:`Tether` and :class:`Cable` carry a spec (:meth:`Disturbance.tether`) and
sample zero. World frame NED (m), body frame FRD (m).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from auv_gym._validation import finite as _finite
from auv_gym._validation import integer as _integer
from auv_gym._validation import nonnegative as _nonnegative
from auv_gym._validation import positive as _positive
from auv_gym.disturbances.profiles import (
    Disturbance,
    DisturbanceSample,
    _array,
    _check_step,
    _freeze,
)

__all__ = ["POOL_WALL_ANCHOR", "Cable", "CableSpec", "Tether", "TetherSpec"]

#: Where the pool scenes tie a tether (world NED, m) -- on the y = -2.5 m wall, 1 m deep. The
#: one definition of the default anchor of TetherSpec, CableSpec and auv_gym/BlueROV2Pool-v1.
POOL_WALL_ANCHOR: tuple[float, float, float] = (0.0, -2.5, 1.0)


class _KeyedSpec:
    """Equality and hashing by ``_key()`` (the specs hold numpy arrays, which dataclass
    equality cannot compare), for specs of the same class only."""

    def _key(self) -> tuple[object, ...]:  # pragma: no cover - overridden
        raise NotImplementedError

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


@dataclass(frozen=True, eq=False)
class TetherSpec(_KeyedSpec):
    """A physical tether to build into the MuJoCo model (a chain of ``segments`` links).

    Attributes:
        anchor: (3,) world-frame NED anchor point in m; default on the pool's
            ``y = -2.5`` m wall, 1 m deep.
        length: unstretched length in m (> 0).
        segments: number of links (integer >= 1).
        mass_per_length: linear mass density in kg/m (> 0).
        drag: linear drag coefficient per vertex in N s/m (>= 0).
        stiffness: axial stiffness of one link in N/m (> 0); a link pulls only when
            stretched beyond ``length / segments`` (it is slack when shorter).

    The mass density includes the water the tether entrains; the vertices are neutrally
    buoyant. Defaults are chosen so the vertex oscillation ``sqrt(2 k / m_vertex)`` stays
    inside the stability region of RK4 at the pool's 10 ms physics step
    (``omega h = 1.8`` < 2.8; ``auv-bench study convergence --scenario pool-tether``).
    """

    anchor: np.ndarray = field(default_factory=lambda: np.array(POOL_WALL_ANCHOR))
    length: float = 3.0
    segments: int = 6
    mass_per_length: float = 0.05
    drag: float = 0.5
    stiffness: float = 500.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "anchor", _freeze(_array("anchor", self.anchor, (3,))))
        object.__setattr__(self, "length", _positive("length", self.length))
        object.__setattr__(self, "segments", _integer("segments", self.segments, 1))
        object.__setattr__(
            self, "mass_per_length", _positive("mass_per_length", self.mass_per_length)
        )
        object.__setattr__(self, "drag", _nonnegative("drag", self.drag))
        object.__setattr__(self, "stiffness", _positive("stiffness", self.stiffness))

    @property
    def mass(self) -> float:
        """Total tether mass in kg."""
        return self.length * self.mass_per_length

    def _key(self) -> tuple[object, ...]:
        return (
            tuple(self.anchor.tolist()),
            self.length,
            self.segments,
            self.mass_per_length,
            self.drag,
            self.stiffness,
        )


@dataclass(frozen=True, eq=False)
class CableSpec(_KeyedSpec):
    """A real ROV tether, physically parameterised (``disturbance="cable"``).

    The defaults are a Blue Robotics Fathom-type ROV tether: 7.6 mm diameter, about
    0.04 kg/m, neutrally buoyant in water, a Kevlar strength member with a breaking strength
    above 1.5 kN (Blue Robotics product data, as quoted in the project's issue #10); Kevlar
    fibre breaks at about 3.5-4 % elongation (DuPont, *Kevlar Aramid Fiber Technical Guide*),
    so the axial stiffness is ``EA ~ 1.5 kN / 0.04 = 37.5 kN``. It is tied to the vehicle at
    its tether penetrator on the rear end cap of the electronics enclosure
    (``attachment``, from the enclosure geometry of ``assets/bluerov2_heavy.xml``).

    Attributes:
        anchor: (3,) world NED anchor (m); default on the pool's ``y = -2.5`` m wall, 1 m deep.
        length: unstretched length (m).
        segments: links of the chain that gives the tether its shape (>= 2).
        diameter: outer diameter d (m).
        mass_per_length: cable mass (kg/m); the vertices also carry the added mass of a
            cylinder in cross-flow, ``rho pi d^2 / 4`` per metre (taken isotropic).
        wet_weight: weight minus buoyancy per metre (N/m); > 0 sinks, < 0 floats, 0 neutral.
        axial_stiffness: ``EA`` (N): the tether, once straight and taut, pulls with
            ``EA / length`` per metre of elongation (see :func:`auv_gym.scene._add_cable`).
        cd_normal: drag coefficient across the cable (about 1.2 for a circular cylinder at
            the Reynolds numbers of an ROV tether, 1e3-1e4; Hoerner, *Fluid-Dynamic Drag*).
        cd_tangential: skin-friction coefficient along it, on the wetted area ``pi d``
            (about 0.01 for a long cylinder in axial flow, same source; small either way).
        damping: structural damping per vertex (N s/m), 0 by default.
        attachment: (3,) body FRD point where the cable leaves the vehicle (m).

    Drag per vertex: ``-1/2 rho d l (cd_n |v_n| v_n + pi cd_t |v_t| v_t)`` with ``l`` the link
    length and ``v_n``, ``v_t`` the velocity through the water across and along the cable.
    """

    anchor: np.ndarray = field(default_factory=lambda: np.array(POOL_WALL_ANCHOR))
    length: float = 3.0
    segments: int = 10
    diameter: float = 0.0076
    mass_per_length: float = 0.04
    wet_weight: float = 0.0
    axial_stiffness: float = 37_500.0
    cd_normal: float = 1.2
    cd_tangential: float = 0.01
    damping: float = 0.0
    attachment: np.ndarray = field(default_factory=lambda: np.array([-0.145, 0.0, -0.02]))

    def __post_init__(self) -> None:
        object.__setattr__(self, "anchor", _freeze(_array("anchor", self.anchor, (3,))))
        object.__setattr__(self, "attachment", _freeze(_array("attachment", self.attachment, (3,))))
        object.__setattr__(self, "segments", _integer("segments", self.segments, 2))
        for name in ("length", "diameter", "mass_per_length", "axial_stiffness"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        for name in ("cd_normal", "cd_tangential", "damping"):
            object.__setattr__(self, name, _nonnegative(name, getattr(self, name)))
        object.__setattr__(self, "wet_weight", _finite("wet_weight", self.wet_weight))

    @property
    def link_length(self) -> float:
        return self.length / self.segments

    def _key(self) -> tuple[object, ...]:
        return (
            tuple(self.anchor.tolist()),
            self.length,
            self.segments,
            self.diameter,
            self.mass_per_length,
            self.wet_weight,
            self.axial_stiffness,
            self.cd_normal,
            self.cd_tangential,
            self.damping,
            tuple(self.attachment.tolist()),
        )


class Tether(Disturbance):
    """A physical tether (see :class:`TetherSpec`), realised by the MuJoCo plant.

    :meth:`sample` is zero; the environment builds :meth:`tether` into the model.
    Arguments are those of :class:`TetherSpec` (anchor m NED, length m, segments,
    mass_per_length kg/m, drag N s/m per vertex, stiffness N/m per link).
    """

    def __init__(
        self,
        anchor: ArrayLike = POOL_WALL_ANCHOR,
        length: float = 3.0,
        segments: int = 6,
        mass_per_length: float = 0.05,
        drag: float = 0.5,
        stiffness: float = 500.0,
    ) -> None:
        self.spec = TetherSpec(
            anchor=anchor,  # type: ignore[arg-type]  # validated in TetherSpec
            length=length,
            segments=segments,
            mass_per_length=mass_per_length,
            drag=drag,
            stiffness=stiffness,
        )

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        _check_step(t, dt)
        return DisturbanceSample.zero()

    def tether(self) -> TetherSpec:
        return self.spec


class Cable(Disturbance):
    """A real ROV tether (see :class:`CableSpec`), realised by the MuJoCo plant; arguments are
    those of :class:`CableSpec`. :meth:`sample` is zero."""

    def __init__(self, **kwargs: Any) -> None:
        self.spec = CableSpec(**kwargs)  # each keyword a CableSpec field's, validated there

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        _check_step(t, dt)
        return DisturbanceSample.zero()

    def tether(self) -> CableSpec:
        return self.spec


def _unique_tether(children: Iterable[Disturbance], owner: str) -> TetherSpec | CableSpec | None:
    specs = [s for s in (c.tether() for c in children) if s is not None]
    if len(specs) > 1:
        raise ValueError(f"{owner}: at most one part may carry a tether, got {len(specs)}")
    return specs[0] if specs else None
