"""The acados side-by-side benchmark: without acados it says how to enable it (make test does
not install acados; the comparison itself is a benchmark, not a test), and the shadow install
renames exactly the libraries whose SONAMEs clash with casadi's."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.studies import perf
from controllers import acados_libs, acados_mpc


def test_perf_acados_without_acados_says_how_to_enable_it(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(acados_libs, "_acados_package", lambda: None)
    assert perf._acados("paper-sim", 1, 1, tmp_path / "report.md") is False  # nothing run
    assert not (tmp_path / "report.md").exists()
    out = capsys.readouterr()
    assert "make acados" in out.out and "AUV_GYM_ACADOS" in out.out
    assert acados_libs.install() is None
    with pytest.raises(RuntimeError, match="make acados"):
        acados_mpc.AcadosMPC(None, 0.05, None, None)


def test_renamed_libraries_are_the_ones_casadi_also_ships():
    """casadi's wheel carries its own libhpipm.so and libblasfeo.so (same SONAMEs as acados'):
    the two the shadow install renames."""
    from pathlib import Path

    import casadi

    root = Path(casadi.__file__).parent
    for name in acados_libs._RENAMED:
        assert (root / name).is_file(), f"casadi no longer ships {name}: rename list stale"


def test_ratio_spread_takes_acados_best_per_repeat_and_reports_min_median_max():
    """Hand-computed: in each repeat ours is divided by the fastest acados configuration of
    that repeat (by its C timers), separately for the step and the feedback."""
    from benchmarks.studies.perf_acados import ratio_spread

    def ep(step, feedback, c_step=(), c_feedback=()):
        return {
            "step": np.array(step),
            "feedback": np.array(feedback),
            "c_step": np.array(c_step),
            "c_feedback": np.array(c_feedback),
        }

    runs = {
        "ours": [ep([1.0], [0.5]), ep([2.0], [0.5]), ep([1.2], [0.6])],
        "acados A": [
            ep([9], [9], [2.0], [1.0]),
            ep([9], [9], [2.0], [0.5]),
            ep([9], [9], [1.0], [1.0]),
        ],
        "acados B": [
            ep([9], [9], [4.0], [0.5]),
            ep([9], [9], [1.0], [1.0]),
            ep([9], [9], [3.0], [2.0]),
        ],
    }
    text = ratio_spread(runs, "ours")
    # step ratios: 1/2, 2/1, 1.2/1 -> 0.50 / 1.20 / 2.00; feedback: 0.5/0.5, 0.5/0.5, 0.6/1
    assert "step: ours / acados' best = 0.50 / 1.20 / 2.00 (min / median / max over 3" in text
    assert "feedback: ours / acados' best = 0.60 / 1.00 / 1.00" in text
    assert "NOT met" in text and "was A in 2 of 3 repeats" in text
    # ours' C calls only: ours' c_step / c_feedback against the same acados best, no verdict
    runs["ours"] = [ep([9], [9], [0.8], [0.25]), ep([9], [9], [0.5], [0.5]), ep([9], [9], [3], [1])]
    text = ratio_spread(runs, "ours", ours_keys=("c_step", "c_feedback"), goal=False)
    # step: 0.8/2, 0.5/1, 3/1 -> 0.40 / 0.50 / 3.00; feedback: 0.25/0.5, 0.5/0.5, 1/1
    assert "step: ours / acados' best = 0.40 / 0.50 / 3.00" in text
    assert "feedback: ours / acados' best = 0.50 / 1.00 / 1.00" in text
    assert "goal" not in text
