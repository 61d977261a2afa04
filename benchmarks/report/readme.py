"""The README's generated paragraphs: text built from committed tables, so that no number or
verdict in it is typed by hand. Each sits between ``<!-- NAME:begin -->`` and
``<!-- NAME:end -->`` markers; ``python -m benchmarks.report.readme`` rewrites them from the
tables, and ``tests/test_readme.py`` checks that the README holds what they give.

* ``rl``: the RL families against the MPC learners, from the ``scenarios.csv`` of
  ``results/rl-seeds`` (model-free families) and ``results/rl-seeds-residual`` (residual
  families), both made by ``auv-bench study rl-seeds``.
"""

from __future__ import annotations

import re
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from benchmarks.harness.outputs import write_atomic

__all__ = ["BLOCKS", "block", "rl_paragraph", "update"]

#: The learner the RL rows are compared with (``benchmarks.studies.rl_seeds.LEARNER``).
LEARNER = "df-gp"


def _family(method: str, kind: str, rows: pd.DataFrame) -> tuple[str, bool]:
    """One RL method's line from its rows of a study's ``scenarios.csv``, and whether it
    meets issue #40's target (every episode finished, below no-gp's mean, everywhere)."""
    n = len(rows)
    finished = int((rows.ended_early == 0).sum())
    below = int(rows.beats_no_gp.astype(bool).sum())
    better = rows[rows.vs_learner == "better"].scenario.tolist()
    worse = int((rows.vs_learner == "worse").sum())
    overlap = int((rows.vs_learner == "overlap").sum())
    text = (
        f"`{method}` ({kind}): every episode in {finished}/{n} scenarios, below no-gp's mean "
        f"in {below}/{n}; against {LEARNER} better in {len(better)}"
        + (f" ({', '.join(better)})" if better else "")
        + f", overlapping in {overlap}, worse in {worse}."
    )
    return text, finished == n and below == n


def _wrap(text: str, first: str, rest: str) -> str:
    return textwrap.fill(
        text,
        width=92,
        initial_indent=first,
        subsequent_indent=rest,
        break_on_hyphens=False,
        break_long_words=False,
    )


def _kind(method: str) -> str:
    """``"model-free"``, or ``"residual on BASE"`` for a residual family (its registry entry's
    base method)."""
    from controllers.registry import METHODS

    base = METHODS[method].kwargs.get("base") if method in METHODS else None
    return f"residual on {base}" if base else "model-free"


def rl_paragraph(results: Path = Path("results")) -> str:
    """The README's RL bullet from the committed rl-seeds studies under ``results``."""
    links, lines, met = [], [], []
    for folder in ("rl-seeds", "rl-seeds-residual"):
        table = results / folder / "scenarios.csv"
        if not table.is_file():
            continue
        links.append(f"[{folder}](results/{folder}/README.md)")
        frame = pd.read_csv(table)
        for method in sorted(m for m in set(frame.method) if m.startswith("rl-")):
            text, ok = _family(method, _kind(method), frame[frame.method == method])
            lines.append(_wrap(text, "  - ", "    "))
            if ok:
                met.append(f"`{method}`")
    head = (
        "**RL against the MPC learners**: three training seeds per family, interquartile "
        "means with 95 % bootstrap intervals per scenario (" + ", ".join(links) + "; generated "
        "by `python -m benchmarks.report.readme`). Issue #40's target, every episode finished "
        "and below no-gp in every scenario, is met by "
        + (", ".join(met) if met else "no family")
        + "."
    )
    return "\n".join([_wrap(head, "* ", "  "), *lines])


#: Every generated block, name -> its text from the committed results.
BLOCKS: dict[str, Callable[[Path], str]] = {"rl": rl_paragraph}


def _span(name: str) -> re.Pattern[str]:
    return re.compile(rf"<!-- {name}:begin -->\n(.*?)<!-- {name}:end -->", re.S)


def block(text: str, name: str) -> str | None:
    """The README text between ``name``'s markers (without its last newline), or None
    without them."""
    match = _span(name).search(text)
    return None if match is None else match.group(1).removesuffix("\n")


def update(readme: Path = Path("README.md"), results: Path = Path("results")) -> list[str]:
    """Rewrite every generated block of ``readme`` from ``results``; the names it changed.

    Raises:
        ValueError: a block's markers are missing."""
    text = readme.read_text()
    changed = []
    for name, make in BLOCKS.items():
        old = block(text, name)
        if old is None:
            raise ValueError(f"{readme}: no <!-- {name}:begin/end --> markers")
        new = make(results)
        if new != old:
            match = _span(name).search(text)
            assert match is not None  # block() found it
            fresh = f"<!-- {name}:begin -->\n{new}\n<!-- {name}:end -->"
            text = text[: match.start()] + fresh + text[match.end() :]
            changed.append(name)
    if changed:
        write_atomic(readme, text)
    return changed


if __name__ == "__main__":
    names = update()
    print("README.md: rewrote " + (", ".join(names) if names else "nothing (up to date)"))
    sys.exit(0)
