"""The stamp of a benchmark result: commit, machine (with its load) and command."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def stamp() -> dict[str, str]:
    """``commit``, ``machine`` (architecture, CPUs, 1-minute load average) and ``command``."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return {
        "commit": commit,
        "machine": f"{platform.machine()} {os.cpu_count()} cpus, load average {load:.1f}",
        "command": " ".join(["python", *sys.argv]),
    }
