"""The single gateway to Eclipse SUMO: binaries and the in-process ``libsumo`` module.

Every other module of :mod:`golfer.sim` takes SUMO from here, so a missing installation is
reported once, in one line, as a :class:`~golfer.errors.MissingDependencyError`.
"""

from __future__ import annotations

import functools
import os
import shutil
from pathlib import Path
from types import ModuleType

from golfer.errors import MissingDependencyError

INSTALL_HINT = "Eclipse SUMO is not installed; install with: pip install 'golfer[sim]'"


@functools.cache
def sumo_home() -> Path:
    """SUMO's installation folder (the ``eclipse-sumo`` wheel, else ``$SUMO_HOME``)."""
    try:
        import sumo  # the eclipse-sumo wheel

        return Path(sumo.SUMO_HOME)
    except ImportError:
        home = os.environ.get("SUMO_HOME")
        if home and Path(home).is_dir():
            return Path(home)
    raise MissingDependencyError(INSTALL_HINT)


@functools.cache
def binary(name: str) -> str:
    """Path of the SUMO program ``name`` (``netgenerate``, ``netconvert``, ``sumo``)."""
    candidate = sumo_home() / "bin" / name
    if candidate.is_file():
        return str(candidate)
    found = shutil.which(name)
    if found is None:
        raise MissingDependencyError(f"SUMO program {name!r} not found. {INSTALL_HINT}")
    return found


def libsumo() -> ModuleType:
    """The ``libsumo`` module (SUMO inside this process; one simulation per process)."""
    sumo_home()
    try:
        import libsumo as module
    except ImportError as exc:
        raise MissingDependencyError(INSTALL_HINT) from exc
    return module


def require_sumo() -> None:
    """Raise :class:`MissingDependencyError` unless SUMO's programs and libsumo are usable."""
    binary("netgenerate")
    binary("netconvert")
    libsumo()
