"""External disturbances for the BlueROV2 environment.

A disturbance gives, per control step, a body-frame FRD wrench ``Delta = [X, Y, Z, Mz]``
(N, N, N, N m) and a world-frame NED water current (m/s), held over the step; a tether is
built into the MuJoCo model instead. The package, by job:

* :mod:`~auv_gym.disturbances.profiles` -- the :class:`Disturbance` interface,
  :class:`DisturbanceSample`, and the profiles (zero, sine, combined sine, square wave,
  ocean current, the authors' :class:`PaperDisturbance`), with the frames, the timing and
  the randomness rules;
* :mod:`~auv_gym.disturbances.composition` -- :class:`Sequence` (a schedule in time),
  :class:`Sum` (superposition) and ``sine_combined_square``;
* :mod:`~auv_gym.disturbances.registry` -- the names: :data:`DISTURBANCES` (read-only),
  :func:`make_disturbance`, :func:`register_disturbance`;
* :mod:`~auv_gym.disturbances.spec` -- the scenario files' nested specs and declared ranges
  (:func:`from_spec`, :class:`Randomized`);
* the physical tethers (:class:`TetherSpec`, :class:`CableSpec`, :class:`Tether`,
  :class:`Cable`, :data:`POOL_WALL_ANCHOR`) live with the model in :mod:`auv_gym.tether`.

Everything is importable from here.
"""

from auv_gym.disturbances.composition import Sequence, Sum, sine_combined_square
from auv_gym.disturbances.profiles import (
    DEFAULT_AXES,
    CombinedSine,
    Disturbance,
    DisturbanceSample,
    OceanCurrent,
    PaperDisturbance,
    Sine,
    SquareWave,
    Zero,
)
from auv_gym.disturbances.registry import (
    BUILTIN_DISTURBANCES,
    DISTURBANCES,
    make_disturbance,
    register_disturbance,
    unregister_disturbance,
)
from auv_gym.disturbances.spec import RANGE_KEY, Randomized, from_spec
from auv_gym.tether import POOL_WALL_ANCHOR, Cable, CableSpec, Tether, TetherSpec

__all__ = [
    "BUILTIN_DISTURBANCES",
    "DEFAULT_AXES",
    "DISTURBANCES",
    "POOL_WALL_ANCHOR",
    "RANGE_KEY",
    "Cable",
    "CableSpec",
    "CombinedSine",
    "Disturbance",
    "DisturbanceSample",
    "OceanCurrent",
    "PaperDisturbance",
    "Randomized",
    "Sequence",
    "Sine",
    "SquareWave",
    "Sum",
    "Tether",
    "TetherSpec",
    "Zero",
    "from_spec",
    "make_disturbance",
    "register_disturbance",
    "sine_combined_square",
    "unregister_disturbance",
]
