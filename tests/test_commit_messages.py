"""The commit-message rule of ``.gitlint`` (subject <= 72 characters, a blank line, a
body), checked over the history since it was introduced, so CI holds it even where the
commit-msg hook was not installed."""

from __future__ import annotations

import configparser
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The first commit the rule holds for (earlier subjects ran to 800 characters).
SINCE = "Lay out benchmarks/ by job; one executor protocol; UsageError"
#: Commits that broke the rule before this test caught them (no commit-msg hook was
#: installed), kept as they are: committed results name later commits by hash (their
#: provenance), so rewriting the history would orphan them. Subject lengths in brackets.
EXEMPT = {
    "72b30f9697": "Study commands build their parsers from options; README RL ... (75)",
    "0d0733e73d": "results/fresh_clone_bench.md: make bench from fresh clones, ... (73)",
}


def _git(*args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True
    ).stdout


def _commits_since_rule() -> list[tuple[str, str, str]]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    log = _git("log", "--no-merges", "--format=%H%x00%s%x00%b%x01")
    commits = []
    for record in log.split("\x01"):
        if not record.strip():
            continue
        sha, subject, body = record.strip("\n").split("\x00")
        commits.append((sha[:10], subject, body))
        if subject == SINCE:
            return commits
    pytest.skip("the history does not reach the commit that introduced the rule (shallow?)")


def test_subjects_fit_72_characters_and_every_commit_has_a_body():
    limit = configparser.ConfigParser()
    limit.read(ROOT / ".gitlint")
    width = limit.getint("title-max-length", "line-length")
    assert width == 72
    long = [
        f"{sha} ({len(s)} chars)"
        for sha, s, _ in _commits_since_rule()
        if len(s) > width and sha not in EXEMPT
    ]
    bare = [sha for sha, _, body in _commits_since_rule() if len(body.strip()) < 20]
    assert not long, f"subjects over {width} characters: {', '.join(long)}"
    assert not bare, f"commits without a body: {', '.join(bare)}"
