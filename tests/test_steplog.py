"""The fast step-log writer gives pandas' own CSV text, byte for byte (pandas is the
reference: ``to_csv(index=False, float_format="%.9g")``, what the logs were written with)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from benchmarks.harness.runner import run_episode
from benchmarks.harness.steplog import step_log_csv
from controllers.base import ControlContext
from controllers.registry import make_method


def _pandas(frame: pd.DataFrame) -> bytes:
    return frame.to_csv(index=False, float_format="%.9g").encode()


def test_every_kind_of_value_is_written_as_pandas_writes_it():
    rng = np.random.default_rng(0)
    floats = rng.normal(0.0, 1.0, 40) * 10.0 ** rng.integers(-12, 12, 40)
    floats[:6] = [np.nan, np.inf, -np.inf, -0.0, 0.1 + 0.2, 1e300]
    frame = pd.DataFrame(
        {
            "x": floats,
            "f32": floats.astype(np.float32),
            "k": np.arange(40) - 7,
            "ok": rng.random(40) > 0.5,
            "status": ["ok", "qp: failed, twice", 'say "no"', "two\nlines", None] * 8,
            "reason": [np.nan] * 39 + ["left the pool: x = 1.6 m"],
            "flag": [True, False, None, True] * 10,
        }
    )
    assert step_log_csv(frame) == _pandas(frame)
    assert step_log_csv(frame.iloc[:0]) == _pandas(frame.iloc[:0])


def test_a_type_it_does_not_know_goes_through_pandas():
    frame = pd.DataFrame({"mixed": ["a", 1.5, None], "when": pd.to_datetime(["2026"] * 3)})
    assert step_log_csv(frame) == _pandas(frame)


@pytest.mark.parametrize("method", ["no-gp", "df-gp", "mhe-mpc"])
def test_real_step_logs_are_pandas_text(method):
    env = gym.make("auv_gym/BlueROV2-v1", disturbance="paper")
    log = run_episode(
        env, make_method(method), seed=3, max_steps=40, context=ControlContext.from_env(env)
    )
    assert log["status"].map(type).eq(str).all()  # a string column among the floats
    assert step_log_csv(log) == _pandas(log)
