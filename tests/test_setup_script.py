"""scripts/setup.sh chooses the torch build (CPU without a GPU) and says what it installs.

Run with ``--dry-run`` from a copy of the script in an empty directory (no ``.venv``), so the
choice is made as on a fresh machine and nothing is installed.
"""

from __future__ import annotations

import functools
import http.server
import os
import shutil
import subprocess
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
UNREACHABLE = "http://127.0.0.1:9/whl/cpu"  # the discard port: connection refused at once


@pytest.fixture
def fresh(tmp_path: Path) -> Path:
    (tmp_path / "repo" / "scripts").mkdir(parents=True)
    shutil.copy(REPO_ROOT / "scripts" / "setup.sh", tmp_path / "repo" / "scripts")
    return tmp_path / "repo"


@pytest.fixture
def cpu_index(tmp_path: Path) -> Iterator[str]:
    """A local HTTP server standing in for the PyTorch CPU index."""
    (tmp_path / "index" / "torch").mkdir(parents=True)
    handler = functools.partial(
        http.server.SimpleHTTPRequestHandler, directory=str(tmp_path / "index")
    )
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_port}"
    server.shutdown()
    server.server_close()


def _dry_run(repo: Path, tmp_path: Path, *, gpu: bool, index: str, **env: str) -> str:
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    fake = bin_dir / "nvidia-smi"
    if gpu:
        fake.write_text('#!/bin/sh\necho "GPU 0: NVIDIA H100 80GB HBM3 (UUID: GPU-1234)"\n')
    else:  # a driver without a GPU lists nothing
        fake.write_text("#!/bin/sh\nexit 9\n")
    fake.chmod(0o755)
    full_env = {k: v for k, v in os.environ.items() if k != "GOLFER_TORCH"}
    full_env.update(PATH=f"{bin_dir}:{os.environ['PATH']}", GOLFER_TORCH_CPU_INDEX=index, **env)
    proc = subprocess.run(
        ["bash", "scripts/setup.sh", "--dry-run"],
        cwd=repo,
        env=full_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert not (repo / ".venv").exists()  # a dry run creates nothing
    return proc.stdout


def test_no_gpu_takes_the_cpu_build(fresh: Path, tmp_path: Path, cpu_index: str) -> None:
    out = _dry_run(fresh, tmp_path, gpu=False, index=cpu_index)
    assert f"torch==2.13.0 CPU build from {cpu_index} (nvidia-smi found no GPU)" in out
    assert "nothing installed" in out


def test_a_gpu_takes_the_cuda_build(fresh: Path, tmp_path: Path, cpu_index: str) -> None:
    out = _dry_run(fresh, tmp_path, gpu=True, index=cpu_index)
    assert "the CUDA build on PyPI (nvidia-smi found NVIDIA H100 80GB HBM3)" in out
    forced = _dry_run(fresh, tmp_path, gpu=True, index=cpu_index, GOLFER_TORCH="cpu")
    assert f"CPU build from {cpu_index} (GOLFER_TORCH=cpu)" in forced


def test_an_unreachable_cpu_index_is_said(fresh: Path, tmp_path: Path) -> None:
    out = _dry_run(fresh, tmp_path, gpu=False, index=UNREACHABLE)
    assert f"{UNREACHABLE} is not reachable" in out and "public PyPI gives the CUDA build" in out


def test_bad_arguments_are_refused(fresh: Path) -> None:
    proc = subprocess.run(
        ["bash", "scripts/setup.sh", "--cpu"], cwd=fresh, capture_output=True, text=True
    )
    assert proc.returncode == 2 and "unknown argument --cpu" in proc.stderr
    assert not (fresh / ".venv").exists()
