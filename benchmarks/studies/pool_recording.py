"""The authors' real pool recordings (``recdata`` format), read with the frame of every column.

The authors' recorder (``bluerov2_trajectory/src/recdata.cpp`` of ``abdelhakim96/mobula_ros1``)
writes 30 comma-separated columns at 10 Hz, no header, no timestamps. What each column is, and
in which frame (``benchmarks/data/pool-recording/README.md`` has the full table):

============  ================================================  =====================
columns       content                                           frame
============  ================================================  =====================
0-2           reference position x, y, z (m)                    world (pool odometry)
3-5           measured position (m; DVL dead reckoning)         world
9-11          reference velocity (m/s), **2x too large**        world
12-14         measured twist, linear (m/s; 0.001 quantised)     **body** (surge, sway)
18            reference yaw (rad), constant 2.094               -
19            odometry quaternion z: never filled (always 0)    -
20-22         DF-GP weights                                     -
26, 27        GP predictions mu_y, mu_x (Delta / m, m/s^2)      body
28, 29        measured disturbance on surge, sway / 13.4 kg     **body**
============  ================================================  =====================

The heading is **not logged** (column 19 is zero): :func:`estimate_heading` fits it from the
log itself, as the angle ``psi`` that best maps the body twist onto the world velocity,
``d(position)/dt = R(psi) (u, v)`` (a 2-D Procrustes fit per window, with its residual). The
world x-y frame of the log and the body frame are both right-handed about the same vertical
axis, so one planar rotation relates them whatever the sign convention of that axis; the
angle is in the log's own x-y frame.

Frames of the quantities this module returns (:class:`Recording`):

* ``position``, ``reference``, ``reference_velocity`` (halved: the generator's factor 2 put
  right), ``velocity_world`` (the body twist rotated by the fitted heading): **world**, m, m/s;
* ``twist`` (u, v), ``delta_body`` (N, the logged ``Delta / 13.4 kg`` times 13.4 kg):
  **body**;
* ``delta_world``: ``R(psi) delta_body``, N, **world**; :func:`along_track` splits it into
  the component along the direction of travel and the radial one (outward from the circle's
  centre).

Bad input raises :class:`RecordingError` with one line naming the file, line and column.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from benchmarks.harness.errors import UsageError

__all__ = [
    "DATA_DIR",
    "METRIC_ROWS",
    "RECDATA_COLUMNS",
    "RECDATA_DT",
    "RECDATA_MASS",
    "Recording",
    "RecordingError",
    "along_track",
    "closest_point_error",
    "estimate_heading",
    "load_recording",
    "method_of",
    "recording_along_track",
    "rotate",
    "write_recdata",
]

#: The recordings shipped with the package (``nominal/``; ``learner/`` once read).
DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "pool-recording"
RECDATA_COLUMNS = 30
RECDATA_DT = 0.1  # s: one row per 0.1 s
RECDATA_MASS = 13.4  # kg: the mass the authors' logger divided Delta by
METRIC_ROWS = 700  # the paper's closest-point error: the first 700 rows (70 s)
HEADING_WINDOW = 10.0  # s: the window of one heading fit


class RecordingError(UsageError):
    """A recording cannot be read; the message names the file, line and column."""


@dataclass(frozen=True)
class HeadingFit:
    """Heading fitted per window. ``time`` (s, window centres), ``psi`` (rad, in the log's
    x-y frame), ``residual`` (m/s, RMS of ``d(position)/dt - R(psi) twist`` in the window)."""

    time: np.ndarray
    psi: np.ndarray
    residual: np.ndarray

    def at(self, t: np.ndarray) -> np.ndarray:
        """Heading (rad) at times ``t``, linearly interpolated between window centres."""
        return np.interp(t, self.time, np.unwrap(self.psi))


@dataclass(frozen=True)
class Recording:
    """One real run, every quantity in a stated frame (module docstring).

    Attributes:
        source: the file.
        time: (n,) s, ``0.1 k``.
        reference, position: (n, 3) m, world.
        reference_velocity: (n, 3) m/s, world (the logged value halved).
        twist: (n, 3) m/s, body (surge, sway, heave).
        delta_body: (n, 2) N, body (surge, sway): the logged ``Delta / 13.4`` times 13.4.
        gp_mean_body: (n, 2) N, body (surge, sway): the logged GP prediction times 13.4.
        weights: (n, 3) the DF-GP weights.
        heading: the fitted heading (:class:`HeadingFit`).
    """

    source: str
    time: np.ndarray
    reference: np.ndarray
    position: np.ndarray
    reference_velocity: np.ndarray
    twist: np.ndarray
    delta_body: np.ndarray
    gp_mean_body: np.ndarray
    weights: np.ndarray
    heading: HeadingFit

    @property
    def name(self) -> str:
        return Path(self.source).stem

    @cached_property
    def psi(self) -> np.ndarray:
        """Heading (n,) rad at every row (world x-y frame of the log)."""
        return self.heading.at(self.time)

    @cached_property
    def velocity_world(self) -> np.ndarray:
        """Horizontal velocity (n, 2) m/s, world -- the body twist rotated by the heading."""
        return rotate(self.twist[:, :2], self.psi)

    @cached_property
    def delta_world(self) -> np.ndarray:
        """Measured disturbance (n, 2) N, world -- ``R(psi) delta_body``."""
        return rotate(self.delta_body, self.psi)


def rotate(vectors: np.ndarray, psi: np.ndarray | float) -> np.ndarray:
    """``R(psi) v`` row by row: planar vectors (n, 2) from the body frame to the world frame
    (use ``-psi`` for world to body)."""
    c, s = np.cos(psi), np.sin(psi)
    x, y = vectors[:, 0], vectors[:, 1]
    return np.column_stack([c * x - s * y, s * x + c * y])


def estimate_heading(
    position: np.ndarray, twist: np.ndarray, dt: float = RECDATA_DT, window: float = HEADING_WINDOW
) -> HeadingFit:
    """Fit ``d(position)/dt = R(psi) twist`` per window of ``window`` s (position (n, 2) world,
    twist (n, 2) body). The world velocity is the central difference of the position; the
    least-squares angle of a 2-D rotation between paired vectors is
    ``atan2(sum(twist x vel), sum(twist . vel))``."""
    n = len(position)
    vel = np.gradient(position, dt, axis=0)
    per = max(2, round(window / dt))
    starts = list(range(0, max(1, n - per + 1), per))
    times, psis, resid = [], [], []
    for s in starts:
        sl = slice(s, min(n, s + per))
        a, b = twist[sl], vel[sl]
        cross = np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        dot = np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])
        psi = float(np.arctan2(cross, dot))
        r = b - rotate(a, psi)
        times.append(dt * (sl.start + sl.stop - 1) / 2)
        psis.append(psi)
        resid.append(float(np.sqrt(np.mean(np.sum(r**2, axis=1)))))
    return HeadingFit(np.array(times), np.array(psis), np.array(resid))


def _rows(path: Path) -> np.ndarray:
    if not path.is_file():
        raise RecordingError(f"{path}: line 0, column 0: no such file")
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise RecordingError(f"{path}: line 1, column 0: not a text file") from None
    rows = []
    for i, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        cells = line.rstrip().rstrip(",").split(",")
        if len(cells) < RECDATA_COLUMNS:
            raise RecordingError(
                f"{path}: line {i}, column {len(cells)}: missing (recdata rows have "
                f"{RECDATA_COLUMNS} columns, this one {len(cells)})"
            )
        values = []
        for j, cell in enumerate(cells[:RECDATA_COLUMNS]):
            try:
                value = float(cell)
            except ValueError:
                what = "missing" if not cell.strip() else f"not a number ({cell.strip()[:20]!r})"
                raise RecordingError(f"{path}: line {i}, column {j}: {what}") from None
            if not np.isfinite(value):
                raise RecordingError(f"{path}: line {i}, column {j}: not finite ({cell!r})")
            values.append(value)
        rows.append(values)
    if len(rows) < 2 * round(HEADING_WINDOW / RECDATA_DT):
        raise RecordingError(
            f"{path}: line {len(rows)}, column 0: too short ({len(rows)} rows; the heading "
            f"fit needs at least {2 * round(HEADING_WINDOW / RECDATA_DT)})"
        )
    return np.array(rows)


def load_recording(path: str | Path, mass: float = RECDATA_MASS) -> Recording:
    """Read one ``recdata`` file (module docstring); RecordingError names file, line, column.
    ``mass`` (kg): what the recorder divided the measured disturbance and the GP predictions
    by (13.4 on the real vehicle; the simulation branch's 11.4 for its recordings)."""
    path = Path(path)
    raw = _rows(path)
    n = len(raw)
    position, twist = raw[:, 3:6], raw[:, 12:15]
    return Recording(
        source=str(path),
        time=np.arange(n) * RECDATA_DT,
        reference=raw[:, 0:3],
        position=position,
        reference_velocity=raw[:, 9:12] / 2.0,  # trajectory.cpp's two-sample difference
        twist=twist,
        delta_body=raw[:, 28:30] * mass,
        gp_mean_body=raw[:, [27, 26]] * mass,  # logged as mu_y, mu_x
        weights=raw[:, 20:23],
        heading=estimate_heading(position[:, :2], twist[:, :2]),
    )


def write_recdata(path: str | Path, columns: dict[int, np.ndarray], n: int) -> None:
    """Write an ``n``-row recdata file with the given 0-based ``columns`` (others zero), in
    the authors' layout (trailing comma). For synthetic logs and simulated runs."""
    table = np.zeros((n, RECDATA_COLUMNS))
    for j, values in columns.items():
        table[:, j] = values
    lines = (",".join(f"{v:.6g}" for v in row) + "," for row in table)
    Path(path).write_text("\n".join(lines) + "\n")


def closest_point_error(recording: Recording, rows: int = METRIC_ROWS) -> float:
    """The paper's metric (m): mean x-y distance of the first ``rows`` measured positions to
    the reference path (the logged reference, densified 20x between rows)."""
    from scipy.spatial import cKDTree

    ref = recording.reference[:, :2]
    dense = np.concatenate(
        [np.linspace(a, b, 20, endpoint=False) for a, b in itertools.pairwise(ref)] + [ref[-1:]]
    )
    dist, _ = cKDTree(dense).query(recording.position[:rows, :2])
    return float(np.mean(dist))


def along_track(
    delta_world: np.ndarray, velocity_world: np.ndarray, position: np.ndarray, centre: np.ndarray
) -> np.ndarray:
    """A world-frame horizontal force (n, 2) split into (along the direction of travel,
    radial outward from ``centre``), from the world velocity and position (n, 2)."""
    speed = np.linalg.norm(velocity_world, axis=1, keepdims=True)
    tangent = np.divide(
        velocity_world, speed, out=np.zeros_like(velocity_world), where=speed > 1e-6
    )
    out = position - centre
    radial = out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-9)
    return np.column_stack(
        [np.sum(delta_world * tangent, axis=1), np.sum(delta_world * radial, axis=1)]
    )


def recording_along_track(recording: Recording) -> np.ndarray:
    """:func:`along_track` of a recording's measured disturbance (N), about the centre of its
    reference circle."""
    return along_track(
        recording.delta_world,
        recording.velocity_world,
        recording.position[:, :2],
        recording.reference[:, :2].mean(axis=0),
    )


def method_of(recording: Recording) -> str:
    """``"nominal"`` (GP columns zero), ``"df-gp"`` (GP in the loop, weights that change) or
    ``"single-gp"`` (GP in the loop, weights constant)."""
    if not np.any(recording.gp_mean_body):
        return "nominal"
    return "df-gp" if np.ptp(recording.weights, axis=0).max() > 0 else "single-gp"
