"""Every command block of the README runs as written (issue 15).

The blocks run in README order, in one fresh directory that looks like a user's checkout after
``bash scripts/demo.sh``: ``golfer-demo/`` is the output of ``golfer demo --quick`` (the same
layout as the full demo's, with less data), ``configs/`` is the repository's, ``womd/validation/``
holds the real WOMD files of ``../shared/womd``, and ``.venv/bin/activate`` activates the
environment running the tests. Bash blocks run with ``bash -euo pipefail``, Python blocks with
this interpreter; each must exit 0.

The two Quickstart blocks are the exception, and are checked for what they are: ``bash
scripts/test.sh`` is the command CI runs (``.ci/run``), so this very suite is its run; ``bash
scripts/demo.sh`` is ``scripts/setup.sh`` (tests/test_setup_script.py) followed by ``golfer demo``,
whose every stage the quick demo above runs.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tarfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
FENCE = re.compile(r"^```([A-Za-z]*)\n(.*?)^```", re.S | re.M)
QUICKSTART = ["bash scripts/demo.sh", "bash scripts/test.sh"]

pytestmark = pytest.mark.slow


def blocks() -> list[tuple[str, str]]:
    """(language, text) of every fenced block of the README, in order."""
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(README.read_text())]


def command_blocks() -> list[tuple[str, str]]:
    return [(lang, text) for lang, text in blocks() if lang in ("bash", "python")]


def test_every_block_is_a_known_kind() -> None:
    kinds = {lang for lang, _ in blocks()}
    assert kinds <= {"bash", "python", ""}, kinds  # no sh/console block escapes the run below
    for lang, text in blocks():
        if lang == "":  # the layout tree
            assert not re.search(r"^\s*(golfer|python|bash|torchrun) ", text, re.M), text


def test_quickstart_is_what_ci_and_the_demo_script_run() -> None:
    quick = [text.strip() for _, text in command_blocks()[:2]]
    assert quick == QUICKSTART
    ci = (REPO / ".ci" / "run").read_text()
    assert re.search(r"^bash scripts/test\.sh$", ci, re.M)
    demo = (REPO / "scripts" / "demo.sh").read_text().splitlines()
    assert "bash scripts/setup.sh" in demo and demo[-1] == 'exec .venv/bin/golfer demo "$@"'


def _checkout(work: Path, quick_demo: Path, womd_dir: Path) -> None:
    """The directory a user has after the Quickstart, pointing at the test's data."""
    (work / "golfer-demo").symlink_to(quick_demo, target_is_directory=True)
    (work / "configs").symlink_to(REPO / "configs", target_is_directory=True)
    val = work / "womd" / "validation"
    val.mkdir(parents=True)
    for name in ("motion_data_one_scenario.tfrecord", "womd_scenario_input.tfrecord"):
        (val / name).symlink_to(womd_dir / name)
    venv_bin = work / ".venv" / "bin"
    venv_bin.mkdir(parents=True)
    activate = Path(sys.prefix) / "bin" / "activate"
    if activate.is_file():
        (venv_bin / "activate").symlink_to(activate)
    else:  # an environment without an activate script: put its bin first on PATH
        (venv_bin / "activate").write_text(f'export PATH="{Path(sys.executable).parent}:$PATH"\n')


def test_every_command_block_runs_as_written(
    quick_demo: Path, womd_dir: Path, tmp_path: Path
) -> None:
    work = tmp_path / "checkout"
    work.mkdir()
    _checkout(work, quick_demo, womd_dir)
    env = {k: v for k, v in os.environ.items() if not k.startswith("GOLFER_TORCH")}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "src"), env.get("PYTHONPATH", "")])
    ran = 0
    for lang, text in command_blocks()[len(QUICKSTART) :]:
        argv = ["bash", "-euo", "pipefail", "-c", text] if lang == "bash" else [sys.executable]
        proc = subprocess.run(
            argv,
            input=text if lang == "python" else None,
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            timeout=1200,
        )
        assert proc.returncode == 0, (
            f"README block failed:\n{text}\n--- stderr ---\n{proc.stderr[-4000:]}"
        )
        ran += 1
    assert ran >= 3
    # What the blocks promise exists.
    for name in ("preds.npz", "ens.npz", "cv.npz", "golfer.pt2", "test.npz", "copy.tfrecord"):
        assert (work / name).stat().st_size > 0, name
    assert len(list((work / "viz").glob("*.png"))) == 2
    assert "validation: soft_map" in (work / "runs" / "b" / "train.log").read_text()
    assert (work / "runs" / "b" / "checkpoints" / "best.pt").is_file()
    assert (work / "runs" / "ddp" / "checkpoints" / "last.pt").is_file()
    with tarfile.open(work / "submission.tar.gz") as tar:
        assert tar.getnames()
