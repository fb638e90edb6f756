"""What every subcommand's --help and options promise, alike across commands (issue 15)."""

from __future__ import annotations

import argparse
import re

import pytest

from golfer.cli.main import SUBCOMMANDS, build_parser


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    (action,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _option(parser: argparse.ArgumentParser, flag: str) -> argparse.Action | None:
    return next((a for a in parser._actions if flag in a.option_strings), None)


def test_device_takes_the_same_choices_everywhere() -> None:
    # point 8: `predict --device` took free text where `train --device` took choices.
    devices = {
        name: _option(p, "--device") for name, p in _subparsers().items() if _option(p, "--device")
    }
    assert {"train", "predict", "demo"} <= set(devices)
    for name, action in devices.items():
        assert action is not None
        assert tuple(action.choices or ()) == ("auto", "cpu", "cuda"), name
        assert action.default == "auto", name
    with pytest.raises(SystemExit):
        build_parser().parse_args(["predict", "--device", "gpu0", "--data", "x", "--out", "y"])


def test_demo_help_states_no_timing_of_its_own() -> None:
    # point 8: "(< 3 min)" in one place, "about 15 seconds" in another, 24-27 s measured. The
    # measured figures live in docs/benchmarks.md with their machine; --help points there.
    demo = _subparsers()["demo"]
    quick = _option(demo, "--quick")
    assert quick is not None and demo.description is not None
    text = f"{demo.description}\n{quick.help}"
    duration = re.compile(r"\d+(\.\d+)?\s*(s|sec|seconds?|min|minutes?)\b")
    assert not duration.search(text), duration.search(text)
    assert "docs/benchmarks.md" in text


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_command_has_an_example_or_description(name: str) -> None:
    parser = _subparsers()[name]
    assert parser.description and len(parser.description) > 40


LONG_COMMANDS = ("simulate", "preprocess", "train", "predict", "evaluate", "viz", "demo")


@pytest.mark.parametrize("name", LONG_COMMANDS)
def test_every_long_command_has_no_progress(name: str) -> None:
    # point 3: viz, predict, evaluate and demo had no --no-progress.
    action = _option(_subparsers()[name], "--no-progress")
    assert action is not None and action.default is False
    assert action.help is not None and "a line every 10 s" in action.help
