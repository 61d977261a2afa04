"""benchmarks.harness.options: a study's options dataclass is its command line."""

from __future__ import annotations

from dataclasses import FrozenInstanceError, dataclass
from pathlib import Path

import pytest

from benchmarks.cli import PERF, STUDIES, TOP_STUDIES
from benchmarks.harness.errors import UsageError
from benchmarks.harness.options import Options, command_line, option, parse


@dataclass(frozen=True)
class Probe(Options):
    sweep: Path = option(positional=True, help="a sweep")
    seeds: int = option(3, help="seeds")
    ratio: float | None = option(None, help="a ratio")
    methods: tuple[str, ...] = option(("a", "b"), help="methods")
    force: bool = option(False, help="a switch")
    mode: str = option("x", choices=("x", "y"), help="a choice")

    def __post_init__(self) -> None:
        if self.seeds < 1:
            raise UsageError("--seeds must be >= 1")


def test_types_defaults_and_the_command_come_from_the_dataclass():
    o = parse(Probe, ["s", "--seeds", "4", "--methods", "m n", "q", "--force"], "auv-bench x")
    assert o == Probe(sweep=Path("s"), seeds=4, methods=("m n", "q"), force=True, command=o.command)
    assert isinstance(o.sweep, Path) and o.ratio is None and o.mode == "x"
    assert o.command == "auv-bench x s --seeds 4 --methods 'm n' q --force"  # reruns as typed
    assert parse(Probe, ["s", "--ratio", "0.5"], "p").ratio == 0.5
    with pytest.raises(FrozenInstanceError):
        o.seeds = 5  # type: ignore[misc]


@pytest.mark.parametrize(
    "argv, message",
    [
        ([], "the following arguments are required: sweep"),
        (["s", "--seeds", "two"], "invalid int value"),
        (["s", "--mode", "z"], "invalid choice"),
        (["s", "--seeds", "0"], "--seeds must be >= 1"),  # __post_init__, as the parser's
        (["s", "--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_input_is_a_usage_error_naming_it(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        parse(Probe, argv, "auv-bench x")
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_a_refusal_while_running_exits_2_with_its_message(capsys):
    def run(options: Probe) -> int:
        raise UsageError(f"{options.sweep} is not trusted")

    with pytest.raises(SystemExit) as stop:
        command_line(Probe, run, "auv-bench x", None)(["s"])
    assert (
        stop.value.code == 2 and "auv-bench x: error: s is not trusted" in capsys.readouterr().err
    )
    assert command_line(Probe, lambda _: None, "auv-bench x", None)(["s"]) == 0


@pytest.mark.parametrize(
    "entry", [*PERF.values(), *STUDIES.values(), *(e[:3] for e in TOP_STUDIES.values())], ids=str
)
def test_every_study_command_is_an_options_dataclass_and_run(entry):
    import importlib

    module_name, options_name, run_name = entry
    module = importlib.import_module(module_name)
    cls = getattr(module, options_name)
    assert issubclass(cls, Options) and callable(getattr(module, run_name))
    assert not hasattr(module, "build_parser")  # no private parser beside the dataclass


def test_a_study_command_parses_from_its_dataclass_and_imports_only_its_module():
    """``auv-bench power``'s flags come from PowerOptions; building the CLI for another
    command imports no study module (nor CasADi)."""
    import subprocess
    import sys

    from benchmarks.cli import parse_command

    args = parse_command(["power", "--sd", "1", "2", "--n", "5", "6"])
    assert args.sd == [1.0, 2.0] and args.n == [5, 6] and args.power == 0.8
    probe = (
        "import sys; from benchmarks.cli import _parser; _parser('list')\n"
        "print(sorted(m for m in sys.modules if m.startswith('benchmarks.studies') "
        "or m == 'casadi'))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
