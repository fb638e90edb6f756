"""Provenance of a benchmark result: commit, machine, load and command (bench/results/*.json)."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]


def git_commit() -> str:
    """Short hash of HEAD, ``+dirty`` when tracked files differ from it."""

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", *args], cwd=REPO, capture_output=True, text=True, check=False
        ).stdout.strip()

    head = git("rev-parse", "--short", "HEAD") or "unknown"
    return head + ("+dirty" if git("status", "--porcelain", "--untracked-files=no") else "")


def stamp(script: str) -> dict[str, Any]:
    """Commit, machine, 1/5/15-minute load averages (other work on the machine) and command."""
    return {
        "commit": git_commit(),
        "machine": f"{platform.machine()} {os.cpu_count()} cpus",
        "load_average_1_5_15min": [round(x, 2) for x in os.getloadavg()],
        "command": " ".join(["python", script, *sys.argv[1:]]),
    }
