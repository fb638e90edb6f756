"""SIGKILL at a random point, then the same command again: identical outputs, nothing left over.

Issue 17: preprocess, train, simulate and submit each run once to completion (the reference),
then again into a fresh output, killed with SIGKILL after a random fraction of the reference's
time, then rerun (train with ``--resume``) until it succeeds. The final outputs must equal the
reference's, no hidden temporary file may remain, and no process of the killed run may live on.
One kill per command by default (CI has two cores); ``GOLFER_KILL_ROUNDS=N`` runs N.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
ROUNDS = int(os.environ.get("GOLFER_KILL_ROUNDS", "1"))
SEED = int(os.environ.get("GOLFER_KILL_SEED", "0"))


def _golfer(args: list[str]) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "OMP_NUM_THREADS": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "golfer", *args],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group, so that survivors can be found
    )


def _finish(args: list[str]) -> float:
    start = time.monotonic()
    proc = _golfer(args)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err.decode(errors="replace")
    return time.monotonic() - start


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _kill_after(args: list[str], delay_s: float) -> None:
    proc = _golfer(args)
    time.sleep(delay_s)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)  # the whole group: as when a machine is preempted
        proc.wait()
        # Workers die with their parent (PR_SET_PDEATHSIG); nothing of the group may survive.
        deadline = time.monotonic() + 10
        while _group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _group_alive(proc.pid), f"processes of the killed {args[0]} live on"
    else:
        proc.communicate()


def _leftovers(root: Path) -> list[str]:
    """Hidden temporaries under ``root`` (atomic-write files and shard directories)."""
    return sorted(
        str(p.relative_to(root))
        for p in root.rglob(".*")
        if p.name.endswith(".tmp") or p.name.startswith(".tmp-")
    )


def _files(root: Path, normalise: Callable[[Path, bytes], bytes] | None = None) -> dict[str, bytes]:
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and not p.name.startswith("."):
            data = p.read_bytes()
            out[str(p.relative_to(root))] = normalise(p, data) if normalise else data
    return out


def _kill_and_rerun(
    tmp_path: Path,
    name: str,
    command: Callable[[Path], list[str]],
    rerun: Callable[[Path], list[str]] | None = None,
    compare: Callable[[Path, Path], None] | None = None,
) -> None:
    reference = tmp_path / f"{name}-ref"
    seconds = _finish(command(reference))
    rng = np.random.default_rng(SEED)
    for round_index in range(ROUNDS):
        out = tmp_path / f"{name}-{round_index}"
        # Python and torch start-up take a good part of the time: kill in the work's share.
        _kill_after(command(out), float(rng.uniform(0.35, 0.95)) * seconds)
        again = rerun(out) if rerun is not None and out.exists() else command(out)
        if rerun is not None and not _resumable(out):
            again = command(out)
        _finish(again)
        assert _leftovers(out) == [], _leftovers(out)
        if compare is not None:
            compare(reference, out)
        else:
            assert _files(out) == _files(reference)


def _resumable(run: Path) -> bool:
    return (run / "checkpoints" / "last.pt").is_file()


def test_preprocess_killed_then_rerun(tmp_path: Path, womd_dir: Path) -> None:
    def command(out: Path) -> list[str]:
        data = str(womd_dir / "*scenario*.tfrecord")  # two files: two shards, two workers
        return [
            "preprocess",
            "--data",
            data,
            "--out",
            str(out),
            "--workers",
            "2",
            "--no-progress",
            "--all-agents",
        ]

    def shard_json_without_timing(path: Path, data: bytes) -> bytes:
        if path.name != "shard.json":
            return data
        meta = json.loads(data)
        meta.pop("seconds", None)
        return json.dumps(meta, sort_keys=True).encode()

    def compare(ref: Path, out: Path) -> None:
        assert _files(out, shard_json_without_timing) == _files(ref, shard_json_without_timing)

    _kill_and_rerun(tmp_path, "preprocess", command, compare=compare)


def test_train_killed_then_resumed(tmp_path: Path, train_cache_dir: Path) -> None:
    from golfer_testing.experiments import tiny_experiment

    from golfer.config import dump_yaml

    config = tiny_experiment(
        f"train.train_cache={train_cache_dir}", max_steps=12, checkpoint_every=3
    )
    path = tmp_path / "tiny.yaml"
    path.write_text(dump_yaml(config))

    def command(out: Path) -> list[str]:
        return [
            "train",
            "--config",
            str(path),
            "--out",
            str(out),
            "--device",
            "cpu",
            "--no-progress",
        ]

    def rerun(out: Path) -> list[str]:
        return ["train", "--resume", str(out), "--device", "cpu", "--no-progress"]

    def compare(ref: Path, out: Path) -> None:
        import torch

        a = torch.load(ref / "checkpoints" / "last.pt", weights_only=True)
        b = torch.load(out / "checkpoints" / "last.pt", weights_only=True)
        assert a["step"] == b["step"] == 12
        for key, value in a["model"].items():
            assert torch.equal(value, b["model"][key]), key

        def steps(run: Path) -> list[tuple[int, float]]:
            lines = (run / "metrics.jsonl").read_text().splitlines()
            return [(r["step"], r["loss"]) for r in map(json.loads, lines) if r["split"] == "train"]

        assert steps(out) == steps(ref)  # every step once, with the same loss
        json.loads((out / "summary.json").read_text())

    _kill_and_rerun(tmp_path, "train", command, rerun=rerun, compare=compare)


def test_simulate_killed_then_rerun(tmp_path: Path) -> None:
    pytest.importorskip("sumolib")

    def command(out: Path) -> list[str]:
        return [
            "simulate",
            "--out",
            str(out),
            "--scenarios",
            "4",
            "--workers",
            "2",
            "--no-progress",
        ]

    _kill_and_rerun(tmp_path, "simulate", command)


def test_submit_killed_then_rerun(tmp_path: Path, one_scenario_path: Path) -> None:
    preds = tmp_path / "cv.npz"
    _finish(
        [
            "predict",
            "--baseline",
            "constant-velocity",
            "--data",
            str(one_scenario_path),
            "--out",
            str(preds),
        ]
    )

    def command(out: Path) -> list[str]:
        return [
            "submit",
            "--predictions",
            str(preds),
            "--data",
            str(one_scenario_path),
            "--out",
            str(out / "submission.tar.gz"),
            "--account-name",
            "me@example.com",
            "--method-name",
            "kill-test",
            "--num-model-parameters",
            "1K",
        ]

    _kill_and_rerun(tmp_path, "submit", command)


@pytest.fixture(scope="module")
def train_cache_dir(tmp_path_factory: pytest.TempPathFactory, womd_dir: Path) -> Path:
    from golfer_testing.experiments import TINY_FEATURES

    from golfer.data import preprocess

    cache = tmp_path_factory.mktemp("kill-cache")
    files = [
        womd_dir / "motion_data_one_scenario.tfrecord",
        womd_dir / "womd_scenario_input.tfrecord",
    ]
    preprocess(files, cache, TINY_FEATURES, all_agents=True, progress=False)
    return cache
