"""The spec language of disturbances: nested tables, with declared ranges redrawn per reset.

A spec is what a scenario file writes, ``{"type": name, **kwargs}`` with ``name`` registered
in :data:`auv_gym.disturbances.registry.DISTURBANCES`; any number in it may instead be a
range ``{"uniform": [low, high]}`` (:data:`RANGE_KEY`). :func:`from_spec` builds it;
with ranges the result is :class:`Randomized`, which draws the parameters from the
generator of every :meth:`~Randomized.reset`: a seed is then a new realisation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import overload

import numpy as np

from auv_gym.disturbances.composition import Sequence, Sum
from auv_gym.disturbances.profiles import Disturbance, DisturbanceSample, _spawn
from auv_gym.disturbances.registry import DISTURBANCES, make_disturbance
from auv_gym.tether import CableSpec, TetherSpec

__all__ = ["RANGE_KEY", "Randomized", "from_spec"]

#: The one form of a declared range in a spec -- ``{"uniform": [low, high]}``.
RANGE_KEY = "uniform"
_Path = tuple[str | int, ...]


def _is_range(value: object) -> bool:
    return isinstance(value, Mapping) and RANGE_KEY in value


def _path_name(path: _Path) -> str:
    """``("segments", 1, 1, "velocity", 0)`` -> ``"segments[1][1].velocity[0]"``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def _ranges(node: object, path: _Path = ()) -> list[tuple[_Path, float, float]]:
    """Every ``{"uniform": [low, high]}`` leaf of a spec, in document order."""
    if _is_range(node):
        assert isinstance(node, Mapping)
        where = _path_name(path) or "disturbance"
        bounds = node[RANGE_KEY]
        if set(node) != {RANGE_KEY}:
            raise ValueError(
                f"{where}: a range is {{{RANGE_KEY} = [low, high]}}, got keys {sorted(node)}"
            )
        if (
            not isinstance(bounds, list | tuple)
            or len(bounds) != 2
            or not all(isinstance(b, int | float) and not isinstance(b, bool) for b in bounds)
        ):
            raise ValueError(
                f"{where}: {RANGE_KEY} must be [low, high] (two numbers), got {bounds!r}"
            )
        low, high = (float(b) for b in bounds)
        if not (math.isfinite(low) and math.isfinite(high) and low <= high):
            raise ValueError(f"{where}: {RANGE_KEY} needs finite low <= high, got {bounds!r}")
        return [(path, low, high)]
    if isinstance(node, Mapping):
        return [r for key, child in node.items() for r in _ranges(child, (*path, str(key)))]
    if isinstance(node, list | tuple):
        return [r for i, child in enumerate(node) for r in _ranges(child, (*path, i))]
    return []


def _substitute(node: object, values: Mapping[_Path, float], path: _Path = ()) -> object:
    """A copy of the spec with each range replaced by its value in ``values``."""
    if _is_range(node):
        return values[path]
    if isinstance(node, Mapping):
        return {key: _substitute(child, values, (*path, str(key))) for key, child in node.items()}
    if isinstance(node, list | tuple):
        return [_substitute(child, values, (*path, i)) for i, child in enumerate(node)]
    return node


def _build(spec: object, where: str = "disturbance") -> Disturbance:
    """A disturbance from a range-free spec (or an existing :class:`Disturbance`)."""
    if isinstance(spec, Disturbance):
        return spec
    if not isinstance(spec, Mapping):
        raise ValueError(
            f"{where}: a disturbance spec is a table {{type = name, ...}}, got "
            f"{type(spec).__name__}"
        )
    kwargs = dict(spec)
    kind = kwargs.pop("type", None)
    if kind not in DISTURBANCES:
        raise ValueError(
            f"{where}: type {kind!r} unknown; allowed: {', '.join(sorted(DISTURBANCES))}"
        )
    if kind == "sequence":
        segments = kwargs.pop("segments", None)
        if not isinstance(segments, list | tuple) or not segments:
            raise ValueError(f"{where}: a sequence needs segments = [[start_s, spec], ...]")
        pairs = []
        for i, seg in enumerate(segments):
            if not isinstance(seg, list | tuple) or len(seg) != 2:
                raise ValueError(f"{where}.segments[{i}] must be a [start_s, spec] pair")
            pairs.append((seg[0], _build(seg[1], f"{where}.segments[{i}]")))
        return Sequence(pairs, **kwargs)
    if kind == "sum":
        parts = kwargs.pop("parts", [])
        if kwargs:
            raise TypeError(f"{where}: a sum takes only parts, got {sorted(kwargs)}")
        return Sum(*(_build(p, f"{where}.parts[{i}]") for i, p in enumerate(parts)))
    try:
        return make_disturbance(kind, **kwargs)
    except TypeError as exc:
        raise TypeError(f"{where} ({kind}): {exc}") from None


def from_spec(spec: Mapping[str, object]) -> Disturbance:
    """A disturbance from a nested spec, as written in a scenario file.

    A spec is ``{"type": name, **kwargs}`` with ``name`` in :data:`DISTURBANCES`; a
    ``"sequence"`` takes ``segments = [[start_s, spec], ...]`` and a ``"sum"`` takes
    ``parts = [spec, ...]``.  Any number in it may instead be a declared range
    ``{"uniform": [low, high]}``: the result is then a :class:`Randomized` disturbance that
    draws those numbers anew at every reset.

    Raises:
        ValueError: unknown type, malformed range or invalid value (the message gives the
            path of the offending entry, e.g. ``disturbance.segments[1]``).
        TypeError: a keyword the disturbance does not take.
    """
    if _ranges(spec):
        return Randomized(spec)
    return _build(spec)


class Randomized(Disturbance):
    """Domain randomisation: a spec with declared ranges, redrawn at every reset.

    At each :meth:`reset` every ``{"uniform": [low, high]}`` entry of ``spec`` is drawn
    independently and uniformly from its range (from a generator spawned from the reset's
    own, so a seed fixes the realisation), the disturbance is built from the resulting spec
    and reset with a second spawned generator (its noise).  :meth:`realisation` returns the
    drawn values by path, e.g. ``{"max_force": 3.2, "segments[1][1].velocity[0]": 0.17}``;
    the environment reports them in the reset ``info["disturbance_realisation"]``.

    A tether is part of the MuJoCo model, built once per environment, so its parameters
    cannot be ranges (``ValueError``).  Before the first reset the disturbance is the one
    at the ranges' midpoints.
    """

    def __init__(self, spec: Mapping[str, object]) -> None:
        self.spec = _plain(spec)
        self.ranges = _ranges(self.spec)
        if not self.ranges:
            raise ValueError("Randomized needs at least one {uniform = [low, high]} entry")
        self._nominal = _build(
            _substitute(self.spec, {p: 0.5 * (lo + hi) for p, lo, hi in self.ranges})
        )
        for corner in (0, 1):  # any ranged tether parameter moves a corner off the midpoint
            built = _build(_substitute(self.spec, {p: b[corner] for p, *b in self.ranges}))
            if built.tether() != self._nominal.tether():
                raise ValueError(
                    "a tether's parameters cannot be ranges: the tether is part "
                    "of the MuJoCo model, built once per environment"
                )
        self._current = self._nominal
        self._values: dict[str, float] = {}

    @property
    def nominal(self) -> Disturbance:
        """The disturbance built with the ranges' nominal values (what it is between
        draws: its own noise, if any, without the declared ranges)."""
        return self._nominal

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        draw_rng, inner_rng = _spawn(rng, 2)
        values = {path: float(draw_rng.uniform(lo, hi)) for path, lo, hi in self.ranges}
        self._current = _build(_substitute(self.spec, values))
        self._current.reset(inner_rng)
        self._values = {_path_name(path): v for path, v in values.items()}

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        return self._current.sample(t, dt)

    def tether(self) -> TetherSpec | CableSpec | None:
        return self._nominal.tether()

    def realisation(self) -> dict[str, float]:
        return dict(self._values)

    @property
    def declared_ranges(self) -> dict[str, tuple[float, float]]:
        """``{path: (low, high)}`` of every ranged number, in document order."""
        return {_path_name(path): (lo, hi) for path, lo, hi in self.ranges}

    def __repr__(self) -> str:
        ranges = ", ".join(f"{_path_name(p)} ~ U({lo:g}, {hi:g})" for p, lo, hi in self.ranges)
        return f"Randomized({self.spec.get('type')!r}; {ranges})"


@overload
def _plain(node: Mapping[str, object]) -> dict[str, object]: ...
@overload
def _plain(node: object) -> object: ...
def _plain(node: object) -> object:
    """A deep copy of a spec made of dicts, lists and scalars (tuples become lists)."""
    if isinstance(node, Mapping):
        return {str(k): _plain(v) for k, v in node.items()}
    if isinstance(node, list | tuple):
        return [_plain(v) for v in node]
    if isinstance(node, Disturbance):
        raise ValueError(
            "a randomised spec must be plain data (tables, lists, numbers), "
            f"not a {type(node).__name__} object"
        )
    return node
