"""``auv-bench demo`` streams one aligned row per method as each finishes (issue #39)."""

from __future__ import annotations

from benchmarks.studies import demo

ROW = {"mean_error_m": 0.01, "max_error_m": 0.02, "mpc_ms_median": 1.0, "failures": 0, "steps": 5}


def test_rows_stream_in_order_and_align_for_long_names(monkeypatch, capsys):
    order = ("pd", "a-rather-long-method-name", "no-gp")
    printed_before_next: list[str] = []

    def fake_rows(_dofs, _seed):
        for name in order:
            yield name, ROW
            # the row is on stdout before the next method's episode starts
            printed_before_next.append(capsys.readouterr().out.splitlines()[-1])

    monkeypatch.setattr(demo, "names", lambda: order)
    monkeypatch.setattr(demo, "rows", fake_rows)
    assert demo.main(["--seed", "0"]) == 0
    assert [line.split()[0] for line in printed_before_next] == list(order)
    starts = {line.index("0.0100") for line in printed_before_next}
    assert len(starts) == 1  # the numbers line up whatever the name's length


def test_run_episode_progress_bar_counts_the_episodes_steps(capsys):
    import gymnasium as gym

    from benchmarks.harness.runner import run_episode
    from controllers.pd import PDController

    env = gym.make("auv_gym/BlueROV2-v1", trajectory="hover", trajectory_kwargs={"duration": 2.0})
    log = run_episode(env, PDController(), progress=True)
    assert len(log) == 40 and "40/40" in capsys.readouterr().err
    run_episode(env, PDController())
    assert capsys.readouterr().err == ""  # silent unless asked
    env.close()


def test_auv_bench_demo_accepts_its_options(monkeypatch, capsys):
    """Issue #37: `auv-bench demo --dofs 4 --seed 0` was refused ('unrecognized
    arguments: --dofs'): the options went through a REMAINDER positional."""
    from benchmarks import cli

    got = {}

    def fake_rows(dofs, seed):
        got.update(dofs=dofs, seed=seed)
        yield "pd", ROW

    monkeypatch.setattr(demo, "names", lambda: ("pd",))
    monkeypatch.setattr(demo, "rows", fake_rows)
    assert cli.main(["demo", "--dofs", "6", "--seed", "3"]) == 0
    assert got == {"dofs": 6, "seed": 3} and "dofs=6, seed=3" in capsys.readouterr().out
