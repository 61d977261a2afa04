"""Calibration quantities against analytic values and the recording's documented facts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.calibrate import disturbance_features, real_features
from benchmarks.cli import main


def test_circle_rms_and_residual_of_a_known_signal():
    rng = np.random.default_rng(0)
    t = np.arange(0, 100, 0.1)
    omega = 0.25
    delta = np.column_stack(
        [
            0.6 * np.cos(omega * t + 0.4) + 0.03 * rng.standard_normal(t.size),
            1.1 * np.sin(omega * t) + 0.2,
        ]
    )
    f = disturbance_features(t, delta, omega)
    assert f["delta_circle_rms_x"] == pytest.approx(0.6 / math.sqrt(2), rel=0.01)
    assert f["delta_circle_rms_y"] == pytest.approx(1.1 / math.sqrt(2), rel=0.01)
    # The 11-sample (1.1 s) centred average keeps the slow sinusoid (attenuated by
    # sin(omega T / 2) / (omega T / 2) for a continuous window; 0.3 % here) and removes most
    # of the white noise: residual 0.03 sqrt(1 - 1/11) on x, 1.1 (1 - sinc) / sqrt(2) on y.
    assert f["delta_residual_x"] == pytest.approx(0.03 * math.sqrt(1 - 1 / 11), rel=0.1)
    loss = 1.0 - math.sin(omega * 0.55) / (omega * 0.55)
    assert f["delta_residual_y"] == pytest.approx(1.1 * loss / math.sqrt(2), rel=0.1)


def test_real_recording_features():
    real, rows, omega = real_features()
    assert real["closest_point_error"] == pytest.approx(0.0593, abs=5e-4)  # the paper's figure
    assert omega == pytest.approx(0.25, rel=0.02)  # period about 25 s
    assert len(rows) == 949


def test_calibrate_cli_writes_the_fit_table(tmp_path):
    assert main(["calibrate", "pool-tether", "--seeds", "1", "--out", str(tmp_path)]) == 0
    table = (tmp_path / "fit.md").read_text()
    for quantity in ("closest_point_error", "delta_circle_rms", "delta_residual"):
        assert quantity in table
    assert (tmp_path / "fit.png").is_file()


def test_phase_of_the_disturbance_relative_to_the_position():
    t = np.arange(0, 100, 0.1)
    omega = 0.25
    position = np.column_stack([2.9 + 0.5 * np.cos(omega * t), -2.4 + 0.5 * np.sin(omega * t)])
    delta = np.column_stack([np.cos(omega * t + 0.5), -np.sin(omega * t)])  # x leads, y inward
    f = disturbance_features(t, delta, omega, position)
    assert f["delta_phase_x_deg"] == pytest.approx(math.degrees(0.5), abs=0.1)
    assert abs(f["delta_phase_y_deg"]) == pytest.approx(180.0, abs=0.1)
