"""``golfer evaluate``: placeholder until its issue lands (replaced by the owner of that issue)."""

from __future__ import annotations

import argparse

HELP = "(not yet available)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    del parser


def run(args: argparse.Namespace) -> int:
    del args
    raise NotImplementedError
