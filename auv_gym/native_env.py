"""The env's per-step arithmetic compiled to C (``native/env.c``): the reference rows, the
observation and the reward.

:meth:`auv_gym.env.BlueROV2Env.step` gathers the references of the preview times, builds the
observation from the delayed measurement and scores the step -- three small Python methods
(``_references``, ``_observation``, ``_reward``: about a dozen list and array operations),
together a twentieth of a pool step. The compiled twin does the same arithmetic in the same
order in one foreign call (built without floating-point contraction, the two agree to the
bit; tests/test_native_env.py). The observation's extras (``observation_extras``) stay in
Python, appended to the compiled part.

Built at first use with :func:`auv_gym._build.build_shared` (the cache of the compiled plant);
without a C compiler the env runs the Python methods (``physics_backend="auto"``).
"""

from __future__ import annotations

import ctypes
from functools import cache
from importlib import resources

import numpy as np

from auv_gym._build import build_shared, c_defines, compiler, layout_slices

__all__ = ["LAYOUT", "NativeObserver", "library", "offsets"]

#: Fields of the per-env array (name, length). TAIL is last and sized per env: the reference
#: rows' offsets (1 + P), the reference rows ((1 + P) x 8), the observation (8 + 4 P).
LAYOUT: tuple[tuple[str, int], ...] = (
    ("N_PREVIEW", 1),  # P, the number of preview times
    ("WEIGHTS", 3),  # reward weights: position, heading, effort
    ("HIGH", 4),  # the action's upper bounds (the effort's scale)
    ("STEP", 1),  # the control step k: the rows k + offset of the reference table
    ("MEAS", 12),  # inputs: the delayed measurement, the true state, the applied wrench
    ("X8", 8),
    ("APPLIED", 4),
    ("TERMS", 3),  # outputs: the reward's terms, the reward, the position error (m)
    ("REWARD", 1),
    ("E_POS", 1),
    ("TAIL", 0),
)


@cache
def offsets() -> dict[str, slice]:
    """Slice of each :data:`LAYOUT` field in the array (TAIL: to the end)."""
    out = layout_slices(LAYOUT)
    assert out["TERMS"].stop == out["REWARD"].start == out["E_POS"].start - 1  # one read
    return out


def _source() -> str:
    return (
        c_defines("E_", offsets()) + (resources.files("auv_gym") / "native" / "env.c").read_text()
    )


@cache
def library() -> ctypes.CDLL | None:
    """The compiled library (built at first use), or None when it cannot be built."""
    if compiler() is None:
        return None  # the plant's library has warned already
    # -fno-builtin-pow: gcc turns pow(x, 2.0) into x * x, Python's ** calls libm's pow
    flags = ("-O2", "-ffp-contract=off", "-fno-fast-math", "-fno-builtin-pow", "-lm")
    path = build_shared(_source(), "auv_gym_env", flags, fallback="the Python observation")
    if path is None:
        return None
    lib = ctypes.CDLL(str(path))
    lib.auv_observe.restype = None
    lib.auv_observe.argtypes = [ctypes.c_void_p] * 2
    return lib


class NativeObserver:
    """One env's array and its foreign call.

    Args:
        lib: the compiled library (:func:`library`).
        ref_index: the reference rows' offsets from the current step, ``(1 + P,)``.
        weights: the reward weights ``(position, heading, effort)``.
        high: the action's upper bounds ``(4,)``.
    """

    def __init__(
        self,
        lib: ctypes.CDLL,
        ref_index: np.ndarray,
        weights: tuple[float, float, float],
        high: np.ndarray,
    ) -> None:
        at = offsets()
        n = len(ref_index)
        tail = at["TAIL"].start
        self.par = np.zeros(tail + n + 8 * n + 8 + 4 * (n - 1))
        self.par[at["N_PREVIEW"]] = n - 1
        self.par[at["WEIGHTS"]] = weights
        self.par[at["HIGH"]] = high
        self.par[tail : tail + n] = ref_index
        self._n = n
        self._out = slice(tail + n, None)  # the reference rows, then the observation
        self._results = slice(at["TERMS"].start, at["E_POS"].stop)
        self._step = at["STEP"].start
        self._inputs = slice(at["MEAS"].start, at["APPLIED"].stop)
        self._call = lib.auv_observe
        self._ptr = ctypes.c_void_p(self.par.ctypes.data)
        self._args = (np.array(ref_index), tuple(weights), np.array(high))
        #: the reference rows (1 + P, 8): the caller writes them when there is no table
        self.refs = self.par[self._out.start : self._out.start + 8 * n].reshape(n, 8)

    def observe(
        self, table: ctypes.c_void_p | None, step: int, inputs: list[float]
    ) -> tuple[np.ndarray, np.ndarray, list[float]]:
        """References, observation and reward of one step.

        Args:
            table: the address of the reference table (rows of 8, C order; the rows
                ``step + offset`` are read), or None when :attr:`refs` holds the rows.
            step: the control step ``k``.
            inputs: the delayed measurement (12), the true state x8 (8) and the applied
                wrench (4), concatenated.

        Returns:
            ``(reference rows (1 + P, 8), observation (8 + 4 P,), [position, heading, effort
            terms, reward, position error (m)])``; the arrays are fresh (views into one new
            array).
        """
        par = self.par
        par[self._step] = step
        par[self._inputs] = inputs
        self._call(self._ptr, table)
        out = par[self._out].copy()
        n = self._n
        return out[: 8 * n].reshape(n, 8), out[8 * n :], par[self._results].tolist()

    def __getstate__(self) -> dict:
        """Pickle / deepcopy (vector envs, SB3): the constructor's arguments."""
        return {"args": self._args}

    def __setstate__(self, state: dict) -> None:
        lib = library()
        if lib is None:
            raise RuntimeError("unpickling a compiled observer needs the compiled library")
        self.__init__(lib, *state["args"])  # type: ignore[misc]
