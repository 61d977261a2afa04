"""Run locks: an OS lock held for the run's lifetime, never a pid read from a file."""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys

import pytest

from benchmarks.harness.store import claim, release_run


def test_a_lock_file_naming_a_live_unrelated_pid_is_not_trusted(tmp_path):
    """Before: any live pid in .lock (pid 1, the parent, the sweep itself) made the run be
    skipped silently. Now only a held OS lock counts."""
    for pid in (1, os.getppid(), os.getpid()):
        (tmp_path / ".lock").write_text(str(pid))
        assert claim(tmp_path)
        release_run(tmp_path)
    assert not (tmp_path / ".lock").exists()


def test_a_lock_held_by_another_process_is_respected_until_it_dies(tmp_path):
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, os, sys, time\n"
            f"fd = os.open({str(tmp_path / '.lock')!r}, os.O_CREAT | os.O_RDWR)\n"
            "fcntl.flock(fd, fcntl.LOCK_EX)\nprint('held', flush=True)\ntime.sleep(60)\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        assert not claim(tmp_path)  # another process runs it
    finally:
        holder.kill()
        holder.wait()
    assert claim(tmp_path)  # the OS dropped the dead holder's lock
    release_run(tmp_path)


def test_the_lock_is_exclusive_between_open_files(tmp_path):
    assert claim(tmp_path)
    fd = os.open(tmp_path / ".lock", os.O_RDWR)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            locked_twice = True
        except BlockingIOError:
            locked_twice = False
        assert not locked_twice
    finally:
        os.close(fd)
        release_run(tmp_path)


def test_a_sweep_waits_for_runs_another_holds_then_runs_what_it_left(tmp_path, short_scenario):
    """Before: a run whose lock another process held was skipped silently, exit 0, and the
    table lacked that seed. Now the sweep waits; the holder here dies without finishing, so
    the sweep runs it itself."""
    from benchmarks.harness.scenarios import load_scenario
    from benchmarks.harness.store import read_summary, run_dir
    from benchmarks.harness.sweep import run_sweep

    path = short_scenario("s.toml", name="s", cycles=0.03, disturbance=None)
    out = tmp_path / "o"
    folder = run_dir(out, "no-gp", 0)
    folder.mkdir(parents=True)
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, os, time\n"
            f"fd = os.open({str(folder / '.lock')!r}, os.O_CREAT | os.O_RDWR)\n"
            "fcntl.flock(fd, fcntl.LOCK_EX)\nprint('held', flush=True)\ntime.sleep(1.5)\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline().strip() == "held"
    ran = run_sweep(load_scenario(path), out, progress=False)
    holder.wait()
    assert ran == [("no-gp", 0)]
    assert read_summary(folder / "summary.json") is not None


def test_zero_or_negative_jobs_are_refused_before_any_work(tmp_path):
    """``perf sweep --jobs 0`` used to hang: a pool of 0 workers never ran anything."""
    from benchmarks.executors import make_executor
    from benchmarks.harness.errors import SweepError
    from benchmarks.studies.perf_sweep import main as perf_sweep

    for jobs in (0, -1, 1.5, True):
        with pytest.raises(SweepError, match="jobs must be a whole number >= 1"):
            make_executor("local", jobs=jobs)
    with pytest.raises(SystemExit):
        perf_sweep(["--jobs", "0"])
    assert not list(tmp_path.iterdir())


def test_force_does_not_replace_a_version_another_sweep_is_still_writing(
    tmp_path, short_scenario, capsys
):
    """Issue #37, item 3: a --force sweep of a new version raced an old one, and both exited
    0 over a folder mixing the versions. Now --force refuses while a run lock is held, and a
    run computed for the old version is not stored once the label has changed."""
    from benchmarks import cli
    from benchmarks.harness.errors import ScenarioChanged
    from benchmarks.harness.provenance import scenario_hash
    from benchmarks.harness.store import store_run

    old = short_scenario("s.toml", name="s", methods=("no-gp",), seeds=2)
    out = tmp_path / "o"
    assert cli.main(["run", str(old), "--out", str(out), "--jobs", "1", "--seeds", "1"]) == 0
    old_hash = scenario_hash((out / "scenario.toml").read_bytes())
    running = out / "runs" / "no-gp" / "seed1"  # the old sweep's run in progress
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, os, time\n"
            f"os.makedirs({str(running)!r}, exist_ok=True)\n"
            f"fd = os.open({str(running / '.lock')!r}, os.O_CREAT | os.O_RDWR)\n"
            "fcntl.flock(fd, fcntl.LOCK_EX)\nprint('held', flush=True)\ntime.sleep(60)\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    new = short_scenario(tmp_path / "s2.toml", name="s", methods=("no-gp",), seeds=2, cycles=0.04)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert cli.main(["run", str(new), "--out", str(out), "--jobs", "1", "--force"]) == 2
        assert "is being run by another sweep" in capsys.readouterr().err
    finally:
        holder.kill()
        holder.wait()
    assert scenario_hash((out / "scenario.toml").read_bytes()) == old_hash  # not replaced
    assert (out / "runs" / "no-gp" / "seed0" / "summary.json").is_file()  # not removed
    # the old sweep's run finishing after a --force replaced the label is not stored
    assert cli.main(["run", str(new), "--out", str(out), "--jobs", "1", "--force"]) == 0
    assert scenario_hash((out / "scenario.toml").read_bytes()) != old_hash
    before = (running / "summary.json").read_bytes()  # the new version's run
    with pytest.raises(ScenarioChanged, match="not stored"):
        store_run(running, {"summary.json": b"{}"}, old_hash)
    assert (running / "summary.json").read_bytes() == before
