"""The authors' pipeline as named switches, each off by default (issue #22).

Our learners and MPC keep units consistent, feed the MPC analytic references and update
the GP every control step; the authors' code (``docs/authors-implementation.md``, sources
in :data:`SWITCHES`) did several things differently. Each difference is a *switch* here, so
that its share of the gap between our Table II and the paper's can be measured alone
(``benchmarks.studies.authors_ablation``). A switch changes only what its source documents; its
values come from their code or their recordings, never from fitting a Table II number.

A pipeline is a set of switch names. It is given to a method as its ``authors`` option
(``make_method("df-gp", authors="all")``) or to every method of a scenario by ``[controller]
authors = ...`` (``benchmarks/scenarios/paper-sim-authors.toml``). Accepted specs
(:func:`resolve`): ``"all"``, ``"none"``, a list of names, and ``"all"`` followed by
``"-name"`` entries to take switches out (``["all", "-unit-mismatch"]``); or a table
``{switches = <spec>, acceleration_lag_s = 0.1}`` that also sets the one numeric value a
switch has (:func:`acceleration_lag`), for sensitivity studies (``fractional_lag = true``
interpolates a lag that is not a whole number of control steps,
:func:`acceleration_lag_split`). Two more table keys serve the chatter calibration of issue
#36: ``code_state = "916ee98" | "c9ee287"`` sets the GP node's library, D^2 window and D^1
rate to those of one of the two commits whose recordings are Table II's rows
(:data:`CODE_STATES`, :func:`code_state`), and ``nominal_noise_N`` the level of the
candidate switch ``nominal-noise`` (:data:`CANDIDATE_SWITCHES`, never part of ``"all"``).

The **flown** switches (:data:`FLOWN_SWITCHES`, issue #35) are the real vehicle's pipeline
in the pool (``abdelhakim96/mobula_ros1@84ccf52``, the commit of the pool recordings), which
differs again from the simulation's: ``"flown"`` names the switches that acted on every real
run (:data:`FLOWN`); ``sway-from-surge`` is the DF-GP runs' wiring alone (the two single-GP
runs were wired correctly; ``benchmarks/studies/gp_channels.py`` shows it in the logs), so a
scenario gives it to the DF-GP method only. ``"all"`` stays the simulation's set.

Where each switch acts: :class:`Pipeline` holds a spec's switches as the hooks that
:class:`controllers.methods.MPCController` calls at each point of its step (settings,
estimator, model step, measurement, the MPC's Delta and references), so the controller has
no switch in its own code:

* at the MPC (every MPC method, the nominal one too): ``unit-mismatch``, ``zero-z``,
  ``zero-ref-velocity``, ``hover-cost``, ``mpc-horizon``, ``measured-delta``, ``gp-rate``;
* at the GP estimator (the GP methods only, through :func:`gp_options`,
  :func:`asgp_options`, :func:`gp_window` and :func:`dense_library`, which the method
  builders pass on): ``features``, ``gp-data``, ``gp-hyper`` and the ``code_state`` table;
* flown, at the MPC: ``flown-horizon``, ``flown-reference``, ``flown-units``,
  ``imu-offsets``, ``flown-noise``, ``flown-gp-rate`` (GP estimators only),
  ``sway-from-surge``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

__all__ = [
    "ACCELERATION_LAG_S",
    "AUTHORS_HORIZON_S",
    "AUTHORS_HOVER_Z",
    "AUTHORS_HYPER",
    "AUTHORS_MASS",
    "AUTHORS_U_BOUNDS",
    "CANDIDATE_SWITCHES",
    "CODE_STATES",
    "FLOWN",
    "FLOWN_DELTA_NOISE",
    "FLOWN_GP_LATENCY",
    "FLOWN_GP_RATE",
    "FLOWN_HORIZON",
    "FLOWN_MASS",
    "FLOWN_MODEL_INERTIA",
    "FLOWN_SWITCHES",
    "FLOWN_U_BOUNDS",
    "GP_D1_RATE",
    "GP_LATENCY",
    "GP_RATE",
    "IMU_OFFSETS",
    "NOMINAL_DELTA_NOISE",
    "SWITCHES",
    "Pipeline",
    "Switch",
    "acceleration_lag",
    "acceleration_lag_split",
    "acceleration_lag_steps",
    "asgp_options",
    "code_state",
    "dense_library",
    "flown_reference",
    "flown_unit_gain",
    "gp_options",
    "gp_window",
    "imu_offset_force",
    "nominal_noise",
    "resolve",
]

#: The rigid-body mass (kg) by which their feature generator divided the measured
#: disturbance (``feature_generator.cpp``, ``m = 11.4``; the real-vehicle code used 13.4).
AUTHORS_MASS = 11.4
#: The heave entry of their MPC's control reference, the hover wrench (N).
AUTHORS_HOVER_Z = 3.95
#: Their GP node -- its loop rate (Hz, ``ros_loop_rate``), the rate while it fills D^1
#: (``rec_rate_factor`` 0.9 of it: 88 samples in 10 s) and the age (s) of the features a
#: cycle uses: it predicts from the message received at the previous cycle's spin, one
#: period earlier (``gp_wind_regression.cpp``).
GP_RATE = 10.0
GP_D1_RATE = 9.0
GP_LATENCY = 0.1
#: Their compiled sim solver (``bluerov2_nmpc/solver``) -- 30 stages of 0.02 s, and its
#: wrench bounds X, Y +-40 N, Z +-60 N, Mz +-100 Nm (the N = 100 / 0.05 s solver of the
#: paper sits unused in ``solver/N100``).
AUTHORS_HORIZON_S = 0.6
AUTHORS_U_BOUNDS = (40.0, 40.0, 60.0, 100.0)
#: How far (s) the acceleration in their measured disturbance lagged the state and
#: command it was combined with, read off their recordings: the measured force lags the
#: applied one by 0.04-0.06 s in the nominal run (``docs/authors-implementation.md``).
ACCELERATION_LAG_S = 0.05


@dataclass(frozen=True)
class Switch:
    """One documented difference of the authors' implementation from ours.

    Attributes:
        name: the switch's name (``authors`` specs, tables).
        summary: what turning it on does, in one sentence.
        source: where in their repositories or recordings the fact comes from.
    """

    name: str
    summary: str
    source: str


_SIM = "abdelhakim96/mobula_ros1@916ee98 (branch figure8)"

#: Every switch, in the order of the ablation table.
SWITCHES: dict[str, Switch] = {
    s.name: s
    for s in (
        Switch(
            "unit-mismatch",
            "the GP learns Delta / m (m = 11.4 kg) and the MPC adds its mean as an "
            "acceleration, so the MPC applies (m - X_udot) / m = 1.23x the learned surge "
            "force and (m - Y_vdot) / m = 2.62x the sway force",
            f"{_SIM}: disturbance_estimation/gp_regression/src/feature_generator.cpp "
            "(Fx_dist / m); bluerov2_nmpc model (disturbance added to the acceleration)",
        ),
        Switch(
            "features",
            "GP inputs per axis [Delta, velocity, wrench] with their first differences "
            "(6-D), history 1 (not for Fast-AGP, separate code with 3-D inputs)",
            f"{_SIM}: disturbance_estimation/gp_regression (feature and regression data models)",
        ),
        Switch(
            "gp-data",
            "D^1 = the first 10 s sampled at 9 Hz (88 samples), inducing points = every "
            "current training input, recomputed each call (not for Fast-AGP, whose "
            "inducing set was dynamic), and neither of our safeguards (no floor on the "
            "fitted noise, no +-60 N clip; their MPC's cap of 50 m/s^2 never acts)",
            f"{_SIM}: gp_regression/launch/common_params.xml (10 s, rec_rate_factor 0.9), "
            "gp_model_type_concatenated.cpp (D^1), libgp_sparse/src/gp.cc (inducing = "
            "samples), bluerov2_nmpc/src/nmpc_bluerov2_2D_main.cpp (F_d_max = 50)",
        ),
        Switch(
            "gp-rate",
            "the GP runs in its own 10 Hz loop beside the MPC: each cycle predicts from the "
            "measurement received one cycle (0.1 s) earlier, and the MPC holds the latest "
            "published prediction",
            f"{_SIM}: gp_regression/launch/common_params.xml (ros_loop_rate 10), "
            "gp_wind_regression.cpp (features from the previous spin, then add, predict, "
            "publish)",
        ),
        Switch(
            "mpc-horizon",
            "the MPC's horizon is 0.6 s (their compiled solver: 30 stages of 0.02 s) with "
            "bounds X, Y +-40 N, Z +-60 N, Mz +-100 Nm; run at their 50 Hz by the scenario's "
            "control_period = 0.02",
            f"{_SIM}: bluerov2_nmpc/solver/nmpc_common.h (NMPC_N 30), nmpc_integrator.c "
            "(step 0.02), nmpc_solver.c (bounds), nmpc_bluerov2_2D_main.cpp (sampleTime "
            "0.02); N = 30 since commit b1702d1",
        ),
        Switch(
            "zero-z",
            "the heave disturbance given to the MPC is zero",
            f"{_SIM}: bluerov2_nmpc/src/nmpc_bluerov2_2D_main.cpp (distFz = zeros)",
        ),
        Switch(
            "zero-ref-velocity",
            "the MPC's reference velocities (u, v, w, r) are zero; only positions and "
            "heading are tracked",
            f"{_SIM}: bluerov2_nmpc/src/nmpc_bluerov2_2D_main.cpp (ref_velocity 0, 0, 0); "
            "bluerov2_trajectory/src/trajectory.cpp",
        ),
        Switch(
            "hover-cost",
            "the control cost penalises u - (0, 0, 3.95, 0), the hover wrench, instead of "
            "our u - (u_hover - Delta)",
            f"{_SIM}: bluerov2_nmpc (control reference)",
        ),
        Switch(
            "measured-delta",
            "the measured disturbance combines the state and wrench with an acceleration "
            "0.05 s older (their feature generator paired the latest cached values of "
            "each stream; the simulator's acceleration lagged)",
            f"{_SIM}: disturbance_estimation/gp_regression/src/feature_generator.cpp "
            "(latest-value callbacks, queue 1, 200 Hz loop, stamps ignored); lag from the "
            "recordings bluerov2_trajectory/figure8/nogpnn.txt",
        ),
    )
}


_REAL = "abdelhakim96/mobula_ros1@84ccf52 (the pool runs)"

#: The real MPC (``bluerov2_nmpc``, compiled from ``solver/*.c``, ``CMakeLists.txt:48-51``) --
#: 50 stages (``solver/nmpc_common.h:64``, ``NMPC_N 50``) of 0.01 s (one RK4 step per stage,
#: ``solver/nmpc_integrator.c:688``), run every 0.02 s (``src/nmpc_bluerov2_2D_main.cpp:15``,
#: ``sampleTime = 0.02``): the horizon is 0.5 s and the model step half the control period.
FLOWN_HORIZON = (50, 0.01)
#: Its wrench bounds X, Y +-80 N, Z, Mz +-160 (``solver/nmpc_solver.c:1505-1508, 1705-1708``).
FLOWN_U_BOUNDS = (80.0, 80.0, 160.0, 160.0)
#: The mass the real feature generator divided the measured disturbance by
#: (``gp_regression/src/feature_generator.cpp:23``, ``m = 13.4``) ...
FLOWN_MASS = 13.4
#: ... and the inertias of the real MPC's model, ``m - X_udot`` and ``m - Y_vdot`` (kg), the
#: divisors of its surge and sway equations, to which the learned ``Delta / 13.4`` is added
#: as an acceleration (``solver/nmpc_integrator.c:157-158``: ``/16.0 + od[0]``,
#: ``/31.9 + od[1]``; the same 13.4, -2.6, -18.5 in ``feature_generator.cpp:23-28``).
FLOWN_MODEL_INERTIA = (16.0, 31.9)
#: The real GP node's loop (``gp_regression/launch/common_params.xml:3``, ``ros_loop_rate``
#: 20 Hz) and the age of its features: one period, as in the simulation's node
#: (:data:`GP_LATENCY`; ``gp_wind_regression.cpp`` is the same file). The recordings' 10 Hz
#: rows cannot resolve either.
FLOWN_GP_RATE = 20.0
FLOWN_GP_LATENCY = 0.05
#: Offsets (m/s^2) the real feature generator added to the x and y acceleration before
#: forming the measured disturbance (``feature_generator.cpp:96``: ``msg->vector.x - 0.15,
#: msg->vector.y + 0.15``). The code does not say whether they cancel a bias of the real
#: IMU; the replica's IMU has none, so here they are an offset of the measured Delta.
IMU_OFFSETS = (-0.15, 0.15)
#: White noise (N, std, surge and sway) added to the replica's measured disturbance so that
#: its part above 0.5 Hz has the std of the four nominal runs' logged disturbance (0.72 /
#: 0.42 N against the replica's 0.14 / 0.21 N): results/flown-calibration/report.md, by
#: ``auv-bench study flown-calibration`` on the nominal MPC's runs (the nominal MPC does not
#: read the measured disturbance, so these runs do not depend on this value).
FLOWN_DELTA_NOISE = (0.764, 0.394)


def flown_unit_gain() -> tuple[float, float]:
    """``(16.0 / 13.4, 31.9 / 13.4)`` = (1.194, 2.381): the factor by which the real MPC
    over-applied the learned surge and sway force. It cancels a model acceleration
    ``Delta / 13.4`` with thrust ``Delta M_ii / 13.4``; a consistent MPC would apply
    ``Delta``."""
    return (FLOWN_MODEL_INERTIA[0] / FLOWN_MASS, FLOWN_MODEL_INERTIA[1] / FLOWN_MASS)


def imu_offset_force() -> tuple[float, float]:
    """The offset (N) that :data:`IMU_OFFSETS` put into the real measured disturbance:
    ``(m - X_udot) a_x`` and ``(m - Y_vdot) a_y`` of the feature generator's
    ``feature_generator.cpp:153-165`` = (-2.4, +4.785) N."""
    return (
        FLOWN_MODEL_INERTIA[0] * IMU_OFFSETS[0],
        FLOWN_MODEL_INERTIA[1] * IMU_OFFSETS[1],
    )


#: The real vehicle's pipeline, switch by switch (module docstring).
FLOWN_SWITCHES: dict[str, Switch] = {
    s.name: s
    for s in (
        Switch(
            "flown-horizon",
            "the MPC has 50 stages of 0.01 s (a 0.5 s horizon, the model step half of the "
            "0.02 s control period: run at 50 Hz by the scenario's control_period = 0.02) "
            "and bounds X, Y +-80 N, Z, Mz +-160; the references are previewed at the "
            "0.01 s step and the delay compensation takes two model steps per period. The "
            "warm start shifts one stage per solve (the real node called no shift)",
            f"{_REAL}: bluerov2_nmpc/CMakeLists.txt:48-51, solver/nmpc_common.h:64, "
            "solver/nmpc_integrator.c:688, solver/nmpc_solver.c:1505-1508, "
            "src/nmpc_bluerov2_2D_main.cpp:15",
        ),
        Switch(
            "flown-reference",
            "every stage's reference is the current one (no preview over the horizon), "
            "its velocity twice the world-frame reference velocity placed in the body-frame "
            "u, v slots (the trajectory node rotated by an attitude it never received); "
            "heading and yaw-rate references as ours",
            f"{_REAL}: src/nmpc_bluerov2_2D.cpp:273-290 (set_reftrajectory: one reference "
            "for all stages), src/nmpc_bluerov2_2D_main.cpp:378-385, "
            "bluerov2_trajectory/src/trajectory.cpp:166-178 (d_theta_2: a two-step "
            "difference over one step); the logged reference velocity of the four nominal "
            "runs is 2.000 x the world-frame reference velocity, rotated by -0.14 deg "
            "(benchmarks/studies/flown.py)",
        ),
        Switch(
            "flown-units",
            "the learned Delta / 13.4 is added as an acceleration to a model of inertia "
            "16.0 (surge) and 31.9 kg (sway): the MPC applies 1.194x the learned surge "
            "force and 2.381x the sway force",
            f"{_REAL}: gp_regression/src/feature_generator.cpp:23-28, 153-165 (Fx_dist / m, "
            "m = 13.4), bluerov2_nmpc/solver/nmpc_integrator.c:157-158",
        ),
        Switch(
            "imu-offsets",
            "the measured disturbance carries the feature generator's acceleration offsets "
            "-0.15 / +0.15 m/s^2, i.e. -2.4 N surge and +4.785 N sway",
            f"{_REAL}: gp_regression/src/feature_generator.cpp:96",
        ),
        Switch(
            "flown-noise",
            "white noise of 0.764 N (surge) and 0.394 N (sway) std on the measured "
            "disturbance, drawn from the episode's seed: the real measured disturbance is "
            "noisier above 0.5 Hz than the replica's (the code does not settle the level; "
            "it is taken from the nominal runs only)",
            "benchmarks/studies/flown.py on benchmarks/data/pool-recording/nominal/ "
            "(results/flown-calibration/report.md)",
        ),
        Switch(
            "flown-gp-rate",
            "the GP runs in its own 20 Hz loop beside the 50 Hz MPC, each cycle predicting "
            "from the measurement received one cycle (0.05 s) earlier",
            f"{_REAL}: gp_regression/launch/common_params.xml:3 (ros_loop_rate 20), "
            "gp_wind_regression.cpp",
        ),
        Switch(
            "sway-from-surge",
            "the MPC's sway disturbance input receives the surge prediction (the DF-GP "
            "runs' wiring: the combiner published mu_x on /gp_disturb_reg/mu/y)",
            f"{_REAL}: launch/bluerov2_nmpc.launch:11-12 (mu/x -> Fx, mu/y -> Fy); the "
            "combiner is not in the repository; the eleven DF-GP recordings' column 26 "
            "(mu/y) follows the measured surge disturbance, gain 0.88-0.96, and the two "
            "single-GP runs' its own axis (results/real-runs/channels.csv)",
        ),
    )
}
#: The flown switches that acted on every real run (``"flown"`` in a spec).
FLOWN = (
    "flown-horizon",
    "flown-reference",
    "flown-units",
    "imu-offsets",
    "flown-noise",
    "flown-gp-rate",
)
#: zero-z held on the real vehicle too (src/nmpc_bluerov2_2D_main.cpp:429, distFz zeros);
#: it is the simulation's switch of the same name.
_FLOWN_PRESET = (*FLOWN, "zero-z")


#: White noise (N, std, surge and sway) that brings the committed pipeline's nominal run up
#: to the authors' nominal recording above 1 Hz in 10-30 s (``nogpnn.txt``: 0.330 / 0.284 N;
#: ``paper-sim-authors``' no-gp, which does not read the measured disturbance: 0.270 / 0.259
#: N, results/chatter-calibration/candidates/baseline/score.csv): ``sqrt(0.330^2 - 0.270^2)
#: / 0.857`` and ``sqrt(0.284^2 - 0.259^2) / 0.857``, 0.857 being the share of a white
#: sequence's std that the target's 1 Hz high-pass keeps at the recorder's 10 Hz. Fitted on
#: the nominal recording only (issue #36, item 2); a table's ``nominal_noise_N`` overrides it.
NOMINAL_DELTA_NOISE = (0.220, 0.135)

#: The authors' GP node at the two commits whose recordings are Table II's rows
#: (``code_state`` in a spec's table). 916ee98 (the lambda rows, Fast-AGP, no-gp): libgp_sparse
#: (``gp.cc:162-263``: inducing = every training input, sigma = 0.1 fixed), D^2 = 10,
#: rec_rate_factor 0.9 (88 D^1 samples). c9ee287 (the GP-MPC recording, ``mohit_gp_final``):
#: libgp_dense (an exact GP with the learned noise; lambda = 1 in every launch file), D^2 = 5,
#: rec_rate_factor 0.8 (78 samples). Sources: ``gp_regression/CMakeLists.txt:62,69-71``,
#: ``launch/common_params.xml:16,18``, ``launch/gp_wind_regression_{x,y,z}.launch:16``, and
#: the row counts of ``data/gp/gp_initial_*.dat`` at each commit. The DF-GP recording
#: (``dft20``, committed at c9ee287) was made by a combiner in no commit; its three GPs'
#: ``gp_initial_x1..z3.dat`` hold 88 samples (rate 0.9), so no committed state is its own.
CODE_STATES: dict[str, dict[str, Any]] = {
    "916ee98": {"library": "sparse", "window": 10, "d1_rate": 9.0},
    "c9ee287": {"library": "dense", "window": 5, "d1_rate": 8.0},
}

#: The hyperparameters their GP node fitted and stored, ``[log l_1..6, log sf, log sn]`` per
#: axis of the 6-D inputs ``[Delta, velocity, wrench]`` and their first differences, on
#: standardised data (libgp's ``CovSum(CovSEard, CovNoise)``, the parameterisation of
#: :class:`controllers.gp.kernels.SEHyper`): line 10 of ``gp_regression/data/gp/
#: gp_initial_{x,y,z}.dat`` at each commit. The node refits them every run
#: (``create_new_gp_initial`` true), so each file holds the fit of the last run before the
#: commit; ``gp-hyper`` uses them instead of our fit.
AUTHORS_HYPER: dict[str, dict[int, tuple[float, ...]]] = {
    "916ee98": {
        0: (
            1.003758351,
            0.673167712,
            1.540546337,
            4.198273411,
            3.96879066,
            4.511900918,
            0.5243414899,
            -3.013819324,
        ),
        1: (
            0.5427928922,
            -0.1003559357,
            1.37388809,
            2.412298769,
            1.522248816,
            2.115766391,
            -0.3307389704,
            -3.399769513,
        ),
        2: (
            0.9267701622,
            0.1138352831,
            0.7253381135,
            2.22042635,
            1.786429966,
            1.488497128,
            0.4386876262,
            -3.554913836,
        ),
    },
    "c9ee287": {
        0: (
            1.357636623,
            0.1639419569,
            0.705722065,
            2.742964799,
            2.230962122,
            1.763745033,
            -0.09852068773,
            -2.96832125,
        ),
        1: (
            1.170795453,
            -0.1529949785,
            1.498748636,
            3.749499821,
            2.351885752,
            3.289136822,
            0.2948114919,
            -3.476736355,
        ),
        2: (
            0.7680697701,
            1.698407789,
            1.835618818,
            2.351058295,
            3.40745443,
            1.306975623,
            0.544171501,
            -2.716157637,
        ),
    },
}

#: Candidate mechanisms of the chatter calibration (issue #36) -- not in ``"all"`` (the
#: committed pipeline), named one by one.
CANDIDATE_SWITCHES: dict[str, Switch] = {
    s.name: s
    for s in (
        Switch(
            "nominal-noise",
            "white noise of 0.220 N (surge) and 0.135 N (sway) std on the measured "
            "disturbance, drawn from the episode's seed: the authors' nominal recording is "
            "noisier above 1 Hz than the emulated nominal run (a floor fitted on nogpnn.txt "
            "only, :data:`NOMINAL_DELTA_NOISE`)",
            f"{_SIM}: bluerov2_trajectory/figure8/nogpnn.txt "
            "(results/chatter-calibration/target.md)",
        ),
        Switch(
            "gp-hyper",
            "the GP methods use the hyperparameters their node stored (the spec's "
            "code_state's, else 916ee98's) instead of fitting them on D^1; needs the 6-D "
            "inputs of 'features' (not Fast-AGP, separate code)",
            f"{_SIM}: disturbance_estimation/gp_regression/data/gp/gp_initial_{{x,y,z}}.dat "
            "line 10 (:data:`AUTHORS_HYPER`)",
        ),
    )
}


def resolve(spec: str | Sequence[str] | Mapping[str, Any] | None) -> frozenset[str]:
    """The switch names of an ``authors`` spec (see the module docstring): ``"all"`` adds
    the simulation's switches, ``"flown"`` the real vehicle's (:data:`FLOWN` and
    ``zero-z``).

    Raises:
        ValueError: an unknown name, a ``-name`` without ``"all"`` or ``"flown"`` before
            it, or a table with keys other than ``switches`` and ``acceleration_lag_s``.
    """
    if spec is None:
        return frozenset()
    if isinstance(spec, Mapping):
        unknown = set(spec) - _TABLE_KEYS
        if unknown:
            raise ValueError(
                f"authors: unknown key(s) {sorted(unknown)}; keys: {', '.join(sorted(_TABLE_KEYS))}"
            )
        code_state(spec)  # validates the value
        nominal_noise(spec)
        if not isinstance(spec.get("fractional_lag", False), bool):
            raise ValueError("authors: fractional_lag must be true or false")
        acceleration_lag(spec)  # validates the value
        return resolve(spec.get("switches"))
    items: Iterable[str] = [spec] if isinstance(spec, str) else spec
    chosen: set[str] = set()
    for item in items:
        if not isinstance(item, str):
            raise ValueError(f"authors: entries must be switch names, got {item!r}")
        if item == "all":
            chosen |= set(SWITCHES)
        elif item == "flown":
            chosen |= set(_FLOWN_PRESET)
        elif item == "none":
            continue
        elif item.startswith("-"):
            name = item[1:]
            _check(name)
            if not chosen:
                raise ValueError(
                    f"authors: {item!r} removes from nothing; put 'all' or 'flown' first"
                )
            chosen.discard(name)
        else:
            _check(item)
            chosen.add(item)
    return frozenset(chosen)


_TABLE_KEYS = {"switches", "acceleration_lag_s", "fractional_lag", "code_state", "nominal_noise_N"}


def code_state(spec: str | Sequence[str] | Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The GP node's settings of the spec table's ``code_state`` (:data:`CODE_STATES`; a
    copy, with its ``commit``), or None: the committed pipeline's (916ee98's rates, our GP
    libraries as the methods build them)."""
    if not isinstance(spec, Mapping) or "code_state" not in spec:
        return None
    name = spec["code_state"]
    if name not in CODE_STATES:
        raise ValueError(
            f"authors: code_state must be one of {', '.join(CODE_STATES)}, got {name!r}"
        )
    return {"commit": name, **CODE_STATES[name]}


def nominal_noise(spec: str | Sequence[str] | Mapping[str, Any] | None) -> tuple[float, float]:
    """``nominal-noise``'s std (N, surge and sway): the table's ``nominal_noise_N`` (two
    numbers >= 0) or :data:`NOMINAL_DELTA_NOISE`."""
    if not isinstance(spec, Mapping) or "nominal_noise_N" not in spec:
        return NOMINAL_DELTA_NOISE
    value = spec["nominal_noise_N"]
    ok = (
        isinstance(value, Sequence)
        and not isinstance(value, str)
        and len(value) == 2
        and all(
            isinstance(v, int | float) and not isinstance(v, bool) and 0 <= v < math.inf
            for v in value
        )
    )
    if not ok:
        raise ValueError(f"authors: nominal_noise_N must be two stds in N >= 0, got {value!r}")
    return (float(value[0]), float(value[1]))


def acceleration_lag(spec: str | Sequence[str] | Mapping[str, Any] | None) -> float:
    """The ``measured-delta`` lag (s): the spec's ``acceleration_lag_s`` if it is a table
    that has one, else :data:`ACCELERATION_LAG_S`."""
    if not isinstance(spec, Mapping) or "acceleration_lag_s" not in spec:
        return ACCELERATION_LAG_S
    lag = spec["acceleration_lag_s"]
    if isinstance(lag, bool) or not isinstance(lag, int | float) or not (0 < lag < math.inf):
        raise ValueError(f"authors: acceleration_lag_s must be a time in s > 0, got {lag!r}")
    return float(lag)


def acceleration_lag_split(
    spec: str | Sequence[str] | Mapping[str, Any] | None, dt: float
) -> tuple[int, float]:
    """The ``measured-delta`` lag as ``(n, f)``: ``n`` whole control steps and a fraction
    ``f`` in [0, 1) of the next, the acceleration being ``(1 - f) a_{k-n} + f a_{k-n-1}``
    (linear interpolation between readings). ``f`` is 0 -- the lag rounded to
    :func:`acceleration_lag_steps` -- unless the spec's table says ``fractional_lag =
    true`` (the real feature generator ran at 200 Hz: its lag need not be whole steps)."""
    if isinstance(spec, Mapping) and spec.get("fractional_lag", False):
        steps = acceleration_lag(spec) / dt
        n = max(1, math.floor(steps + 1e-9))
        f = steps - n
        return n, (f if f > 1e-9 else 0.0)
    return acceleration_lag_steps(spec, dt), 0.0


def acceleration_lag_steps(spec: str | Sequence[str] | Mapping[str, Any] | None, dt: float) -> int:
    """The ``measured-delta`` lag in control steps of ``dt`` s (at least 1)."""
    return max(1, round(acceleration_lag(spec) / dt))


def _check(name: str) -> None:
    if name not in SWITCHES and name not in FLOWN_SWITCHES and name not in CANDIDATE_SWITCHES:
        raise ValueError(
            f"authors: unknown switch {name!r}; switches: {', '.join(SWITCHES)}, "
            f"{', '.join(FLOWN_SWITCHES)}, {', '.join(CANDIDATE_SWITCHES)}, or 'all' / 'flown'"
        )


# ---------------------------------------------------------------- the switches at work
class Pipeline:
    """The switches of one ``authors`` spec as the hooks
    :class:`controllers.methods.MPCController` calls at each point of its step; with no
    switch every hook is the identity, so the controller's own code has no switch in it.

    Each hook applies the chosen switches that act at its point, in a fixed order (the
    tables below), so switches compose: ``measured-delta`` first replaces the acceleration,
    then ``imu-offsets`` and the noises add their forces to that measurement.

    Args:
        spec: an ``authors`` spec (:func:`resolve`).
    """

    def __init__(self, spec: str | Sequence[str] | Mapping[str, Any] | None = None) -> None:
        self.spec = spec
        self.switches = resolve(spec)
        self._context: Any = None  # the ControlContext of :meth:`reset`

    # -- construction and solver build
    def mpc_config(self, config: Any) -> Any:
        """The MPC's settings (:class:`~controllers.mpc.MPCConfig`) at construction:
        ``hover-cost`` -> their cost ``u - (0, 0, 3.95, 0)``, eq. (12a)."""
        if "hover-cost" in self.switches:
            config = replace(config, u_ref_mode="hover", u_ref=(0.0, 0.0, AUTHORS_HOVER_Z, 0.0))
        return config

    def estimator(self, estimator: Any) -> Any:
        """The disturbance estimator: ``gp-rate`` / ``flown-gp-rate`` hold a GP's
        prediction between the GP node's cycles
        (:class:`~controllers.estimators.SampledEstimator` at 10 / 20 Hz)."""
        from controllers.estimators import GPEstimator, SampledEstimator

        if "gp-rate" in self.switches and isinstance(estimator, GPEstimator):
            estimator = SampledEstimator(estimator, GP_RATE, GP_LATENCY)
        if "flown-gp-rate" in self.switches and isinstance(estimator, GPEstimator):
            estimator = SampledEstimator(estimator, FLOWN_GP_RATE, FLOWN_GP_LATENCY)
        return estimator

    def model_step(self, control_period: float) -> tuple[float, int]:
        """The MPC model's step (s) and model steps per control period: the control period
        itself, or under ``flown-horizon`` the real MPC's 0.01 s.

        Raises:
            ValueError: ``flown-horizon`` with a control period that is not a whole number
                of 0.01 s steps."""
        if "flown-horizon" not in self.switches:
            return control_period, 1
        step = FLOWN_HORIZON[1]
        substeps = round(control_period / step)
        if substeps < 1 or abs(substeps * step - control_period) > 1e-9:
            raise ValueError(
                f"flown-horizon: the control period {control_period} s is not a whole number "
                f"of the real MPC's {step} s steps (the pool runs: control_period = 0.02)"
            )
        return step, substeps

    def solver_config(self, config: Any, control_period: float) -> Any:
        """The settings the solver is built with: ``mpc-horizon`` -> their compiled sim
        solver (0.6 s, tighter bounds); ``flown-horizon`` -> the real MPC (50 x 0.01 s)."""
        if "mpc-horizon" in self.switches:
            n = max(1, round(AUTHORS_HORIZON_S / control_period))
            config = replace(config, N=n, u_bounds=AUTHORS_U_BOUNDS)
        if "flown-horizon" in self.switches:
            config = replace(config, N=FLOWN_HORIZON[0], u_bounds=FLOWN_U_BOUNDS)
        return config

    # -- episode
    def reset(self, context: Any) -> None:
        """Start an episode (a :class:`~controllers.base.ControlContext`): the model gain,
        the acceleration history of ``measured-delta`` and the noise stream of
        ``flown-noise`` / ``nominal-noise`` (from the episode's seed, 0 when none)."""
        self._context = context
        # unit-mismatch: the learned Delta / m acts as an acceleration over the inertia M
        self.model_gain = np.ones(4)
        if "unit-mismatch" in self.switches:
            self.model_gain[:3] = np.asarray(context.params.mass_4dof)[:3] / AUTHORS_MASS
        if "flown-units" in self.switches:  # the real MPC: Delta / 13.4 over 16.0, 31.9 kg
            self.model_gain[:2] = flown_unit_gain()
        # measured-delta: the accelerations of the last lag + 1 readings (+ 1 for a
        # fractional lag), oldest first
        lag, self._lag_fraction = acceleration_lag_split(self.spec, context.dt)
        self._accelerations: deque[np.ndarray] = deque(maxlen=lag + 1 + (self._lag_fraction > 0))
        seed = 0 if context.seed is None else context.seed
        self._noise_rng = np.random.default_rng([seed, 35])

    def measurement(self, m: Any) -> Any:
        """The :class:`~controllers.measurement.Measurement` the estimator is given:
        ``measured-delta``, ``imu-offsets``, ``flown-noise``, ``nominal-noise``, in that
        order."""
        for name, hook in _MEASUREMENT_HOOKS:
            if name in self.switches:
                m = hook(self, m)
        return m

    def stale_acceleration(self, m: Any) -> Any:
        """``measured-delta``: eq. (9) with the acceleration of the reading ``n`` control
        steps back and this reading's state and wrench,
        ``Delta_k = M (a_{k-n} - f(x_k, u_{k-1}, 0))``, ``n`` =
        :func:`acceleration_lag_steps` (the default 0.05 s: 1 step at 20 Hz, 2 at 50 Hz; a
        spec may set ``acceleration_lag_s``, and with ``fractional_lag = true`` a lag of
        ``n + f`` steps takes ``(1 - f) a_{k-n} + f a_{k-n-1}``).

        Their feature generator combined the latest acceleration, velocity and command
        whenever it ran; the simulator's acceleration still reflected earlier commands
        while the new one was in use, so each sample mixed control intervals. The mismatch
        is ``M (a_{k-n} - a_k)`` -- about minus the wrench's change over those steps -- which
        is what their recordings show (``docs/authors-implementation.md``)."""
        from auv_gym.dynamics import measured_delta

        self._accelerations.append(np.array(m.acceleration))
        stale = self._accelerations[0]  # the oldest held: lag steps back once filled
        f = self._lag_fraction
        if f > 0 and len(self._accelerations) == self._accelerations.maxlen:
            # n + f steps back: between the readings n and n + 1 steps back
            stale = (1.0 - f) * self._accelerations[1] + f * self._accelerations[0]
        return replace(
            m,
            acceleration=stale,
            disturbance=measured_delta(
                np.asarray(m.state), stale, np.asarray(m.applied), self._context.params
            ),
        )

    def add_force(self, m: Any, xy: Sequence[float]) -> Any:
        """The measurement with ``xy`` (N, surge and sway) added to its measured disturbance
        and the acceleration shifted by it over this model's inertia (still eq. (9)):
        ``imu-offsets`` (:func:`imu_offset_force`, the real feature generator's -0.15 /
        +0.15 m/s^2) and the noises (a standard normal draw times their std)."""
        force = np.zeros(4)
        force[:2] = xy
        inertia = np.asarray(self._context.params.mass_4dof, dtype=float)
        return replace(
            m,
            acceleration=np.asarray(m.acceleration) + force / inertia,
            disturbance=np.asarray(m.disturbance) + force,
        )

    # -- the MPC's inputs
    def wired(self, delta: np.ndarray) -> np.ndarray:
        """The estimate as the MPC's disturbance inputs receive it (N, Nm): a copy, or under
        ``sway-from-surge`` with the surge estimate in the sway input (the real DF-GP runs'
        wiring)."""
        delta = np.array(delta, dtype=float)
        if "sway-from-surge" in self.switches:
            delta[1] = delta[0]
        return delta

    def model_delta(self, delta: np.ndarray) -> np.ndarray:
        """The ``Delta`` (N, Nm) the MPC's model receives for an estimate: the
        :meth:`wired` estimate, scaled and zeroed (``unit-mismatch`` scales x, y, z by
        ``M_ii / m``, ``flown-units`` x, y by ``M_ii / 13.4`` of the real MPC, ``zero-z``
        zeroes heave)."""
        delta = self.wired(delta) * self.model_gain
        if "zero-z" in self.switches:
            delta[2] = 0.0
        return delta

    def references(self, refs: np.ndarray) -> np.ndarray:
        """The MPC's references (N + 1, 8): ``zero-ref-velocity`` zeroes u, v, w, r;
        ``flown-reference`` holds the first reference with twice its world-frame velocity
        (:func:`flown_reference`)."""
        if "zero-ref-velocity" in self.switches:
            refs[:, [3, 4, 5, 7]] = 0.0  # u, v, w, r
        if "flown-reference" in self.switches:
            refs = flown_reference(refs)
        return refs


def _imu_offsets(pipeline: Pipeline, m: Any) -> Any:
    return pipeline.add_force(m, imu_offset_force())


def _flown_noise(pipeline: Pipeline, m: Any) -> Any:
    noise = pipeline._noise_rng.standard_normal(2)
    return pipeline.add_force(m, np.asarray(FLOWN_DELTA_NOISE) * noise)


def _nominal_noise(pipeline: Pipeline, m: Any) -> Any:
    noise = pipeline._noise_rng.standard_normal(2)
    return pipeline.add_force(m, np.asarray(nominal_noise(pipeline.spec)) * noise)


#: The measurement's switches, in the order they act (one noise stream: the draws follow).
_MEASUREMENT_HOOKS = (
    ("measured-delta", Pipeline.stale_acceleration),
    ("imu-offsets", _imu_offsets),
    ("flown-noise", _flown_noise),
    ("nominal-noise", _nominal_noise),
)


def flown_reference(refs: np.ndarray) -> np.ndarray:
    """``flown-reference``: the first reference (8,) at every stage, its u, v replaced by
    twice the world-frame reference velocity ``R(psi_ref) (u_ref, v_ref)`` (the real
    trajectory node's output, which the MPC read as body-frame u, v)."""
    first = np.array(refs[0], dtype=float)
    c, s = math.cos(first[6]), math.sin(first[6])
    u, v = first[3], first[4]
    first[3], first[4] = 2.0 * (c * u - s * v), 2.0 * (s * u + c * v)
    return np.tile(first, (refs.shape[0], 1))


# ---------------------------------------------------------------- the estimator's switches
# (the method builders of controllers.methods pass these to GPEstimator and the ASGP)
def gp_options(
    spec: str | Sequence[str] | Mapping[str, Any] | None, with_code_state: bool = True
) -> dict[str, Any]:
    """``GPEstimator`` keyword arguments of the estimator's switches: ``features`` -> first
    differences; ``gp-data`` -> D^1 at their 9 Hz, no noise floor, no clip; ``gp-rate`` ->
    every sample the 10 Hz GP loop takes joins D^1 (our 10 Hz); the table's ``code_state``
    -> its D^1 rate; ``gp-hyper`` -> their stored hyperparameters (``with_code_state=False``:
    neither of the last two, for Fast-AGP's own code)."""
    from controllers.gp.kernels import SEHyper

    switches = resolve(spec)
    options: dict[str, Any] = {}
    if "features" in switches:
        options["differences"] = True
    if "gp-rate" in switches:  # every sample of the 10 Hz loop, our D^1 rate
        options.update(d1_stride=1)
    if "gp-data" in switches:
        options.update(d1_rate=GP_D1_RATE, min_noise_std=0.0, delta_bound=math.inf)
    state = code_state(spec) if with_code_state else None
    if state is not None:  # the node's rate while it records D^1 at that commit
        options.update(d1_rate=state["d1_rate"])
    if "gp-hyper" in switches and with_code_state:  # not Fast-AGP (3-D inputs, own code)
        commit = "916ee98" if state is None else state["commit"]
        options["hyper"] = {
            j: SEHyper.from_theta(np.array(theta)) for j, theta in AUTHORS_HYPER[commit].items()
        }
    return options


def gp_window(spec: str | Sequence[str] | Mapping[str, Any] | None, default: int) -> int:
    """The D^2 window of the spec's ``code_state`` (:data:`CODE_STATES`), else
    ``default``."""
    state = code_state(spec)
    return default if state is None else int(state["window"])


def dense_library(
    spec: str | Sequence[str] | Mapping[str, Any] | None, name: str, lambdas: Sequence[float]
) -> bool:
    """Whether the spec's ``code_state`` linked the dense GP library (c9ee287). There every
    launch file sets lambda = 1, so the dense library's forgetting (``libgp_dense/src/gp.cc:
    404-441``) never acted and is not emulated: other forgetting factors are refused.

    Raises:
        ValueError: the dense state with forgetting factors other than one lambda = 1."""
    state = code_state(spec)
    if state is None or state["library"] != "dense":
        return False
    if any(lam != 1.0 for lam in lambdas) or len(lambdas) != 1:
        raise ValueError(
            f"{name}: code_state {state['commit']} ran one GP with lambda = 1 (its dense "
            f"library's forgetting is not emulated); got lambdas {list(lambdas)}"
        )
    return True


def asgp_options(spec: str | Sequence[str] | Mapping[str, Any] | None) -> dict[str, Any]:
    """ASGP overrides: ``gp-data`` -> inducing points = the current training inputs."""
    return {"inducing": "inputs"} if "gp-data" in resolve(spec) else {}
