"""Committed records stay runnable (issue #38, item 7): every command a committed report
says it was made with parses with today's CLI, a module named for ``python -m`` exists
(or the sentence says an older CLI made it and gives today's command), a recorded command
reruns as written (quoted for a shell), and equation tags have one form."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import re
import shlex
import subprocess
from pathlib import Path

import pytest

from benchmarks.cli import parse_command
from benchmarks.harness.provenance import command_text

ROOT = Path(__file__).resolve().parents[1]


def _tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files", *patterns], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    return [ROOT / f for f in out]


def _commands(text: str) -> list[str]:
    """The ``auv-bench`` commands a report records: in its ``Command:`` / ``Built by``
    lines and in its code blocks (continuation lines joined)."""
    found = []
    for line in text.splitlines():
        if line.startswith(("Command:", "Commands:", "Built by")):
            found += re.findall(r"`((?:\.venv/bin/)?auv-bench [^`]+)`", line)
    for block in re.findall(r"^```[^\n]*\n(.*?)^```", text, flags=re.M | re.S):
        for line in block.replace("\\\n", " ").splitlines():
            if line.strip().startswith(("auv-bench ", ".venv/bin/auv-bench ")):
                found.append(line.strip())
    return found


def _argv(command: str) -> list[str]:
    words = shlex.split(command, comments=True)
    for stop in ("|", ">", "&&", ";"):
        if stop in words:
            words = words[: words.index(stop)]
    # a template's placeholder ($S, S) stands for a number
    return ["0" if re.fullmatch(r"\$\w+|[A-Z]", w) else w for w in words[1:]]


REPORTS = [p for p in _tracked("results") if p.suffix == ".md"]


def test_the_reports_record_commands():
    assert sum(len(_commands(p.read_text(encoding="utf-8"))) for p in REPORTS) > 100


@pytest.mark.parametrize("report", REPORTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_recorded_command_parses_with_todays_cli(report):
    for command in _commands(report.read_text(encoding="utf-8")):
        err = io.StringIO()
        try:
            with contextlib.redirect_stderr(err):
                parse_command(_argv(command))
        except SystemExit:
            pytest.fail(f"{command}\n  does not parse today: {err.getvalue().strip()}")


def test_a_retired_command_is_told_as_such():
    """A ``python -m benchmarks.X`` of a module that is gone must say an older CLI made it
    (and the report then gives today's command beside it)."""
    stale = []
    for path in [*REPORTS, *_tracked("docs/*.md", "README.md")]:
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"python -m (benchmarks(?:\.\w+)+)", text):
            if importlib.util.find_spec(m.group(1)) is not None:
                continue
            sentence = text[m.start() : text.find("\n\n", m.start())]
            if "older CLI" not in text[max(0, m.start() - 200) : m.end() + 40] + sentence:
                stale.append(f"{path.relative_to(ROOT)}: {m.group(0)}")
    assert not stale, "\n".join(stale)


def test_a_recorded_command_reruns_as_written():
    argv = ["SWEEP", "--label", "Pipeline: the authors' one (lag 0.05 s); a $HOME"]
    text = command_text("auv-bench study table2-verdict", argv)
    assert shlex.split(text) == ["auv-bench", "study", "table2-verdict", *argv]
    assert command_text("auv-bench perf rl", []) == "auv-bench perf rl"


def test_equation_tags_have_one_form():
    """``eq. (N)`` / ``eqs. (A)-(B)``, as the paper prints them (never the bare number)."""
    loose = []
    for path in _tracked("*.py", "*.md"):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("results/") or rel == "CHANGELOG.md":
            continue  # records: written when they were made
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if re.search(r"\beqs?\. ?\d", line):
                loose.append(f"{rel}:{n}: {line.strip()}")
    assert not loose, "\n".join(loose)


def _shipped_with_committed_label() -> list[str]:
    from benchmarks.harness.scenarios import list_scenarios

    return [n for n in list_scenarios() if (ROOT / "results" / n / "scenario.toml").is_file()]


@pytest.mark.parametrize("name", _shipped_with_committed_label())
def test_a_shipped_scenario_runs_what_its_committed_label_ran(name):
    """Shipped scenario files may move on from the labels of their committed sweeps (the
    ``sensor_noise`` alias became ``sensors``), but only in wording: each loads to the same
    scenario as it runs, aliases resolved, so the committed numbers stay the ones to expect."""
    from benchmarks.harness.scenarios import load_scenario, load_scenario_text

    label = ROOT / "results" / name / "scenario.toml"
    shipped = load_scenario(name)
    committed = load_scenario_text(label.read_bytes(), str(label))
    assert shipped.version_differences(committed) == []
    assert "sensor_noise" not in shipped.env  # the retired keyword is gone from shipped files


def test_reproduce_says_when_the_committed_table_came_from_another_version(tmp_path):
    """``auv-bench reproduce``'s note: nothing for the same file; "runs the same" for an
    alias-only change (``sensor_noise = false`` is ``sensors = "ideal"``); the differing
    field for a real change."""
    from benchmarks.cli import committed_version_note
    from benchmarks.harness.scenarios import SCENARIO_DIR

    shipped = (SCENARIO_DIR / "paper-sim.toml").read_text()
    label = tmp_path / "paper-sim" / "scenario.toml"
    label.parent.mkdir()
    label.write_text(shipped)
    assert committed_version_note("paper-sim", tmp_path) is None
    assert 'sensors = "ideal"' in shipped
    label.write_text(shipped.replace('sensors = "ideal"', "sensor_noise = false"))
    note = committed_version_note("paper-sim", tmp_path)
    assert note is not None and "runs the same" in note
    label.write_text(shipped.replace('sensors = "ideal"', "sensor_noise = true"))
    note = committed_version_note("paper-sim", tmp_path)
    assert note is not None and "differs in env.sensors" in note
    assert committed_version_note("paper-sim", tmp_path / "none") is None


def test_a_study_evaluates_a_migrated_scenario_as_its_committed_sweep_ran_it(tmp_path):
    """committed_version: the committed label when it runs the same as the shipped file
    (paper-sim's label still says sensor_noise = false), so new runs share the committed
    runs' digest; the shipped file when the label differs in what runs, or there is none."""
    from benchmarks.harness.scenarios import SCENARIO_DIR, committed_version, load_scenario

    label = ROOT / "results" / "paper-sim" / "scenario.toml"
    assert "sensor_noise = false" in label.read_text()  # the older wording, kept as label
    chosen = committed_version("paper-sim", ROOT / "results")
    assert chosen.source == str(label) and chosen.digest != load_scenario("paper-sim").digest
    changed = tmp_path / "paper-sim" / "scenario.toml"
    changed.parent.mkdir()
    changed.write_text(
        (SCENARIO_DIR / "paper-sim.toml").read_text().replace("seeds = 10", "seeds = 3")
    )
    assert committed_version("paper-sim", tmp_path).digest == load_scenario("paper-sim").digest
    assert committed_version("paper-sim", tmp_path / "none").source.endswith("paper-sim.toml")
