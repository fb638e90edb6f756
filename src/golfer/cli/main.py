"""Entry point of the ``golfer`` command.

Each subcommand is a module ``golfer.cli.<name>`` with ``HELP`` (one line), ``DESCRIPTION``,
``add_arguments(parser)`` and ``run(args) -> int``. Subcommand modules import heavy libraries
inside ``run`` so that ``golfer --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from golfer import __version__
from golfer.errors import GolferError

SUBCOMMANDS = (
    "inspect",
    "stats",
    "simulate",
    "preprocess",
    "train",
    "predict",
    "evaluate",
    "submit",
    "viz",
    "view",
    "export",
    "demo",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="golfer",
        description=(
            "Multi-agent trajectory prediction on the Waymo Open Motion Dataset: read WOMD, "
            "simulate WOMD-format data with SUMO, preprocess, train the Golfer model, predict, "
            "evaluate with the challenge metrics, write submissions and pictures."
        ),
    )
    parser.add_argument("--version", action="version", version=f"golfer {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"golfer.cli.{name}")
        p = sub.add_parser(
            name,
            help=module.HELP,
            description=getattr(module, "DESCRIPTION", module.HELP),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        rc = int(args._run(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        return rc
    except GolferError as exc:
        print(f"golfer {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"golfer {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # `golfer evaluate --json | head`: the reader left. Point stdout at /dev/null so that
        # the interpreter's own final flush does not raise again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        print(f"golfer {args.command}: output closed early (broken pipe)", file=sys.stderr)
        return 141
    except OSError as exc:
        print(f"golfer {args.command}: error: {describe_os_error(exc)}", file=sys.stderr)
        return 1
    except MemoryError:
        print(f"golfer {args.command}: error: out of memory", file=sys.stderr)
        return 1


def describe_os_error(exc: OSError) -> str:
    """One line naming the file(s) and the system's reason: "out.npz: Permission denied"."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    if not names:
        return reason
    if len(names) == 2:
        return f"{names[1]}: {reason} (writing through {names[0]})"
    return f"{names[0]}: {reason}"


if __name__ == "__main__":
    sys.exit(main())
