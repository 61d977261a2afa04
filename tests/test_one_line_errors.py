"""One-line errors naming the file (issue #23, point 10): corrupt summaries and timings, a
summary holding a list, a directory or a binary file as scenario, a broken grid index, a
grid value too long for a folder name."""

from __future__ import annotations

import json

import pytest

from benchmarks import cli
from benchmarks.harness.grids import expand
from benchmarks.harness.scenarios import load_scenario


def _run(tmp_path, short_scenario, extra=""):
    path = short_scenario("s.toml", disturbance=None, extra=extra)
    out = tmp_path / "o"
    assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
    return out


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("summary.json", "{not json", "unreadable summary"),
        ("summary.json", "[]", "a summary must be a JSON object"),
        ("timing.json", "{not json", "unreadable timing"),
    ],
)
def test_a_corrupt_run_file_is_one_line_naming_it(
    tmp_path, capsys, name, content, message, short_scenario
):
    out = _run(tmp_path, short_scenario)
    path = out / "runs/no-gp/seed0" / name
    path.write_text(content)
    capsys.readouterr()  # the run's progress bar
    assert cli.main(["table", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and str(path) in err


def test_a_directory_or_a_binary_file_as_scenario(tmp_path, capsys):
    (tmp_path / "d.toml").mkdir()
    assert cli.main(["check", str(tmp_path / "d.toml")]) == 2
    assert "is a directory" in capsys.readouterr().err
    (tmp_path / "b.toml").write_bytes(b"\xff\xfe\x00binary")
    assert cli.main(["check", str(tmp_path / "b.toml")]) == 2
    assert "not a text (UTF-8) file" in capsys.readouterr().err


def test_a_broken_grid_index_is_one_line(tmp_path, capsys, short_scenario):
    out = _run(tmp_path, short_scenario, '[grid]\n"env.reset_noise_scale" = [0.01]')
    (out / "grid.json").write_text(json.dumps({}))
    capsys.readouterr()  # the run's progress bar
    assert cli.main(["table", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a grid index" in err


def test_a_long_grid_value_gives_a_short_folder_name(short_scenario):
    path = short_scenario("s.toml", disturbance=None)
    long_value = [[round(0.001 * i, 3) for i in range(1, 200)]]
    ((name, _, _),) = expand(load_scenario(path), {"env.preview_times": long_value})
    assert len(name) <= 120 and name.startswith("preview_times-")


def test_replay_of_a_log_with_inf_names_file_line_and_column(tmp_path, capsys):
    cols = ["time", "x", "y", "z", "u", "v", "w", "psi", "r", "delta_x", "delta_y"]
    rows = [
        ",".join(cols),
        ",".join(["0"] * 11),
        ",".join(["0.05", "0", "0", "0", "inf"] + ["0"] * 6),
    ]
    log = tmp_path / "log.csv"
    log.write_text("\n".join(rows) + "\n")
    assert cli.main(["replay", str(log), "--format", "csv", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{log}: line 3, column 'u': not finite ('inf')" in err


def test_an_unwritable_run_folder_is_one_line(tmp_path, capsys, short_scenario):
    import os

    if os.geteuid() == 0:
        pytest.skip("root may write any folder")
    out = _run(tmp_path, short_scenario)
    folder = out / "runs/no-gp/seed1"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        capsys.readouterr()
        argv = ["run", str(tmp_path / "s.toml"), "--out", str(out), "--seeds", "2", "--jobs", "1"]
        assert cli.main(argv) == 2
        assert "run folder not writable" in capsys.readouterr().err
    finally:
        folder.chmod(0o700)


def test_replay_of_a_log_shorter_than_d1_is_refused(tmp_path, capsys):
    """Before: a log of under 10 s gave an all-NaN table and exit 0."""
    cols = ["time", "x", "y", "z", "u", "v", "w", "psi", "r", "delta_x", "delta_y"]
    rows = [",".join(cols)] + [",".join([f"{0.05 * k:.2f}"] + ["0"] * 10) for k in range(100)]
    log = tmp_path / "short.csv"
    log.write_text("\n".join(rows) + "\n")
    assert cli.main(["replay", str(log), "--format", "csv", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "covers 4.95 s" in err


@pytest.mark.parametrize(
    ("body", "says"),
    [
        ("[env]\nreset_noise_scale = 1e300\n", "reset_noise_scale must be <= max_position_error"),
        (
            '[run]\nmethods = ["gp-mpc"]\n[method.gp-mpc]\nwindow = 1000000000\n',
            "window must be <= 2000",
        ),
    ],
)
def test_absurd_values_fail_at_check_not_in_the_run(tmp_path, capsys, body, says):
    """Issue #37, item 7: ``check`` printed ``ok`` for values the run could not survive."""
    from benchmarks import cli

    path = tmp_path / "absurd.toml"
    path.write_text(f'name = "absurd"\n{body}')
    assert cli.main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert says in err and len(err.strip().splitlines()) == 1
