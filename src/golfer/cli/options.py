"""Command-line options that several subcommands share, spelled once."""

from __future__ import annotations

import argparse

from golfer.config import DEVICES


def add_device_argument(parser: argparse.ArgumentParser, what: str = "the model runs") -> None:
    """``--device auto|cpu|cuda`` (:func:`golfer.config.resolve_device` reads it)."""
    parser.add_argument(
        "--device",
        choices=DEVICES,
        default="auto",
        help=f"where {what} (default auto: cuda if available)",
    )
