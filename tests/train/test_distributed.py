"""Two processes under torchrun (gloo, CPU) against one process on the same data."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from golfer.train import train

from .conftest import tiny_experiment, write_config

REPO = Path(__file__).resolve().parents[2]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _run(nproc: int, config: Path, out: Path) -> dict[str, Any]:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "OMP_NUM_THREADS": "1"}
    launcher = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        f"--nproc-per-node={nproc}",
        "--master-addr=127.0.0.1",
        f"--master-port={_free_port()}",
        "-m",
    ]
    cmd = [*launcher, "golfer", "train", "--config", str(config), "--out", str(out)]
    cmd += ["--device", "cpu", "--no-progress"]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    assert len(lines) == 1, proc.stdout  # only rank 0 reports
    result: dict[str, Any] = json.loads(lines[0])
    return result


@pytest.mark.slow
def test_two_ranks_give_the_metrics_of_one(
    tmp_path: Path, train_cache: Path, val_glob: str
) -> None:
    # lr 0 keeps the weights at their (seeded) initialisation, so both runs validate the same
    # model: sharding validation over ranks and gathering must not change the metrics; the
    # training loss (mean over the global batch, goal masking off) must not change either.
    config = tiny_experiment(
        f"train.train_cache={train_cache}",
        f"train.val_data={val_glob}",
        "model.goal_enabled=false",
        lr=0.0,
        max_steps=2,
        checkpoint_every=100,
        val_batch_size=4,
    )
    path = write_config(tmp_path / "c.yaml", config)
    one = train(config, tmp_path / "one", device="cpu", progress=False)
    two = _run(2, path, tmp_path / "two")
    v1, v2 = one.validation, two["validation"]
    assert v1["num_targets"] == v2["num_targets"] > 0
    for key in ("soft_map", "map", "min_ade", "min_fde", "miss_rate", "overlap_rate", "loss"):
        assert v2[key] == pytest.approx(v1[key], rel=1e-5, abs=1e-6), key
    assert two["final_loss"] == pytest.approx(one.final_loss, rel=1e-4)
    assert (tmp_path / "two" / "checkpoints" / "last.pt").is_file()
    assert not list((tmp_path / "two").glob("**/*.tmp"))
