"""v1's behaviour pinned (issue #38): each id and physics backend reproduces its golden
rollout (``tests/golden_v1.py``, recorded before the EnvConfig refactor) to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from auv_gym._build import compiler
from tests.golden_v1 import BACKENDS, IDS, PATH, rollout


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("key", list(IDS))
def test_rollout_is_bit_identical_to_the_golden_one(key: str, backend: str) -> None:
    if backend == "native" and compiler() is None:
        pytest.skip("no C compiler: the native backend falls back to Python")
    golden = np.load(PATH)
    got = rollout(IDS[key], backend)
    for field, value in got.items():
        want = golden[f"{key}_{backend}_{field}"]
        assert value.shape == want.shape, field
        np.testing.assert_array_equal(value, want, err_msg=f"{key} {backend} {field}")
