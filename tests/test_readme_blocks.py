"""The README's generated paragraphs hold what the committed tables give (no hand-typed
verdict), and the generator counts a hand-built table right."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from benchmarks.report.readme import BLOCKS, block, rl_paragraph, update

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_blocks_are_generated_from_the_committed_tables():
    text = (ROOT / "README.md").read_text()
    for name, make in BLOCKS.items():
        assert block(text, name) == make(ROOT / "results"), (
            f"README block {name!r} is stale: run `python -m benchmarks.report.readme`"
        )


def _study(folder: Path, rows: list[tuple]) -> None:
    columns = ["scenario", "method", "ended_early", "beats_no_gp", "vs_learner"]
    folder.mkdir(parents=True)
    pd.DataFrame(rows, columns=columns).to_csv(folder / "scenarios.csv", index=False)


def test_the_rl_paragraph_counts_a_hand_built_table(tmp_path):
    """Three scenarios: rl-a finishes all, is below no-gp in all and better than df-gp in
    one (the target met); rl-b loses episodes in one and is below no-gp in one."""
    _study(
        tmp_path / "rl-seeds",
        [
            ("s1", "rl-a", 0, True, "better"),
            ("s2", "rl-a", 0, True, "overlap"),
            ("s3", "rl-a", 0, True, "worse"),
            ("s1", "rl-b", 2, False, "worse"),
            ("s2", "rl-b", 0, True, "worse"),
            ("s3", "rl-b", 0, False, "worse"),
            ("s1", "no-gp", 0, False, "worse"),
        ],
    )
    # residual families say their base, the registry's
    _study(
        tmp_path / "rl-seeds-residual",
        [
            ("s1", "rl-residual-ppo", 0, True, "worse"),
            ("s1", "rl-residual-dfgp-ppo", 0, True, "overlap"),
        ],
    )
    text = " ".join(rl_paragraph(tmp_path).split())  # unwrapped
    assert "is met by `rl-a`, `rl-residual-dfgp-ppo`, `rl-residual-ppo`." in text
    assert (
        "`rl-a` (model-free): every episode in 3/3 scenarios, below no-gp's mean in 3/3; "
        "against df-gp better in 1 (s1), overlapping in 1, worse in 1." in text
    )
    assert "every episode in 2/3 scenarios, below no-gp's mean in 1/3" in text
    assert "`rl-residual-ppo` (residual on no-gp): every episode in 1/1" in text
    assert "`rl-residual-dfgp-ppo` (residual on df-gp): every episode in 1/1" in text
    assert "no-gp` (" not in text  # only the RL rows get a line


def test_update_rewrites_only_a_stale_block(tmp_path):
    _study(tmp_path / "results" / "rl-seeds", [("s1", "rl-a", 0, True, "better")])
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- rl:begin -->\nold text\n<!-- rl:end -->\nend\n")
    assert update(readme, tmp_path / "results") == ["rl"]
    assert block(readme.read_text(), "rl") == rl_paragraph(tmp_path / "results")
    assert readme.read_text().startswith("intro\n") and readme.read_text().endswith("end\n")
    assert update(readme, tmp_path / "results") == []  # up to date: untouched
