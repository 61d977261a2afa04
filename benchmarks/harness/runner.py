"""The closed-loop episode runner: one (env, controller) episode -> a per-step log."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd
from tqdm import tqdm

from auv_gym.dynamics import CONTROL_NAMES, STATE_NAMES
from auv_gym.env import BlueROV2Env
from controllers.base import ControlContext, Controller
from controllers.measurement import Truth
from controllers.registry import AXES

__all__ = ["base_env", "run_episode"]


def base_env(env: gym.Env) -> BlueROV2Env:
    """The :class:`~auv_gym.env.BlueROV2Env` inside ``env``'s wrappers (``env.unwrapped``)."""
    base = env.unwrapped
    if not isinstance(base, BlueROV2Env):
        raise TypeError(f"expected an auv_gym BlueROV2Env inside the wrappers, got {base!r}")
    return base


#: The step log's wall-clock columns (ms) -- they differ between two runs of one seed.
TIMING_COLUMNS = ("act_ms", "mpc_ms", "prepare_ms", "estimator_ms")
#: The namespace of a controller's own diagnostics in the step log.
EXTRA_PREFIX = "extra_"


def _diagnostics(controller: Controller, extra: Any) -> dict[str, float]:
    """``stats.extra`` as step-log columns ``extra_<key>``: string keys, real numbers.

    Raises:
        TypeError: a key that is not a string or a value that is not a real number (the
            message names the controller and the key)."""
    out = {}
    for key, value in dict(extra).items():
        if not isinstance(key, str):
            raise TypeError(f"{controller.name}: stats.extra key {key!r} is not a string")
        if isinstance(value, bool) or not isinstance(value, int | float | np.number):
            raise TypeError(
                f"{controller.name}: stats.extra[{key!r}] = {value!r} is not a real number"
            )
        out[EXTRA_PREFIX + key] = float(value)
    return out


def run_episode(
    env: gym.Env,
    controller: Controller,
    *,
    seed: int = 0,
    max_steps: int | None = None,
    context: ControlContext | None = None,
    progress: bool = False,
) -> pd.DataFrame:
    """Run one episode and return one row per control step (``progress``: a tqdm bar of the
    steps on stderr, out of the episode's length, ``BlueROV2Env.episode_steps``).

    Columns: ``time`` (s, end of the step); the measurement the controller acted on at the
    step's start: ``meas_time`` (s), ``meas_<state>`` and ``meas_{u,v,w,r}dot`` (what
    :mod:`benchmarks.studies.replay` replays); true state ``x, y, z, u, v, w, psi, r``;
    reference ``ref_*``; applied wrench ``X, Y, Z, Mz``; ``position_error`` (m); true lumped
    disturbance over the step ``delta_*`` (N), the same with respect to the controller's model
    ``delta_model_*`` (they differ only under model mismatch), the controller's prediction for
    the same
    step ``delta_pred_*``/``delta_var_*`` (made at its start), the measured disturbance the
    controller's estimator was given at that start ``delta_meas_*`` (N; NaN for a controller
    that measures none);
    ``act_ms`` (the wall time of :meth:`Controller.act`, timed by the harness), ``mpc_ms``
    (the controller's own account of its RTI step after the measurement: only the feedback
    phase when the preparation held), ``prepare_ms`` (the wall time of the next step's
    preparation, :meth:`Controller.prepare`, done after the action, timed by the harness),
    ``estimator_ms`` (the controller's own account), ``qp_iterations``,
    ``status``, ``failed``, ``clipped``,
    ``reward``, ``terminated``, true ``roll`` and ``pitch`` (rad, ZYX Euler), in 6-DOF
    ``thrusters_saturated``, on the last step of an episode that ended early its
    ``termination_reason``, and the controller's ``stats.extra`` under their own namespace,
    ``extra_<key>`` (e.g. DF-GP ``extra_eta_x_0``): a controller's diagnostics can never
    shadow a logged or scored column (:data:`EXTRA_PREFIX`).
    """
    context = context or ControlContext.from_env(env, seed=seed)
    controller.reset(context)
    obs, info = env.reset(seed=seed)
    rows: list[dict[str, Any]] = []
    done = False
    total = base_env(env).episode_steps if max_steps is None else max_steps
    bar = tqdm(
        total=total, desc=getattr(controller, "name", "episode"), unit="step", disable=not progress
    )
    while not done and (max_steps is None or len(rows) < max_steps):
        seen = info  # what the controller acts on: the measurement of the last step
        start = time.perf_counter()  # the harness times every controller itself
        action = controller.act(obs, info)
        act_ms = (time.perf_counter() - start) * 1e3
        stats = controller.stats
        start = time.perf_counter()
        controller.prepare()  # the next step's preparation, while the plant moves
        prepare_ms = (time.perf_counter() - start) * 1e3
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        row = {"time": info["time"], "meas_time": seen["measurement_time"]}
        row.update(
            zip((f"meas_{n}" for n in STATE_NAMES), seen["measured_state"].tolist(), strict=True)
        )
        row.update(
            zip(
                (f"meas_{n}dot" for n in ("u", "v", "w", "r")),
                seen["measured_acceleration"].tolist(),
                strict=True,
            )
        )
        row.update(zip(STATE_NAMES, info["state"].tolist(), strict=True))
        row.update(zip((f"ref_{n}" for n in STATE_NAMES), info["reference"].tolist(), strict=True))
        row.update(zip(CONTROL_NAMES, info["action"].tolist(), strict=True))
        row["position_error"] = info["position_error"]
        row.update(zip((f"delta_{a}" for a in AXES), info["delta"].tolist(), strict=True))
        # the same truth with respect to the controller's model (differs under model mismatch)
        truth = Truth.from_info(info, context.params).disturbance
        row.update(zip((f"delta_model_{a}" for a in AXES), truth.tolist(), strict=True))
        row.update(
            zip(
                (f"delta_pred_{a}" for a in AXES),
                np.asarray(stats.delta_pred).tolist(),
                strict=True,
            )
        )
        row.update(
            zip((f"delta_var_{a}" for a in AXES), np.asarray(stats.delta_var).tolist(), strict=True)
        )
        row.update(
            zip(
                (f"delta_meas_{a}" for a in AXES),
                np.asarray(stats.delta_meas).tolist(),
                strict=True,
            )
        )
        row.update(
            act_ms=act_ms,
            mpc_ms=stats.mpc_ms,
            prepare_ms=prepare_ms,
            estimator_ms=stats.estimator_ms,
            qp_iterations=stats.qp_iterations,
            status=stats.status,
            failed=stats.failed,
            clipped=info["action_clipped"],
            reward=reward,
            terminated=terminated,
        )
        row.update(roll=info["roll"], pitch=info["pitch"])
        if "thrusters_saturated" in info:
            row["thrusters_saturated"] = info["thrusters_saturated"]
        if terminated:
            row["termination_reason"] = info.get("termination_reason", "")
        row.update(_diagnostics(controller, stats.extra))
        rows.append(row)
        bar.update(1)
    bar.close()
    return pd.DataFrame(rows)
