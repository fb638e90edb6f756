"""The ``golfer`` command line; see :func:`golfer.cli.main.main`."""

from golfer.cli.main import main

__all__ = ["main"]
