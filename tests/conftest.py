"""Shared fixtures: where the real WOMD files live, and small helpers.

Tests that need ``../shared/womd`` skip with a reason where it is absent (a user's machine);
with ``GOLFER_REQUIRE_SHARED=1`` (CI) they fail instead.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DIR = Path(os.environ.get("GOLFER_SHARED_DIR", REPO_ROOT.parent / "shared"))
WOMD_DIR = SHARED_DIR / "womd"


def require_shared(path: Path) -> Path:
    """``path`` if it exists; otherwise skip (or fail under GOLFER_REQUIRE_SHARED=1)."""
    if path.exists():
        return path
    message = f"shared test data not found: {path}"
    if os.environ.get("GOLFER_REQUIRE_SHARED") == "1":
        pytest.fail(message + " (GOLFER_REQUIRE_SHARED=1)")
    pytest.skip(message)


@pytest.fixture(scope="session")
def womd_dir() -> Path:
    """Directory of the real WOMD test files."""
    return require_shared(WOMD_DIR)


@pytest.fixture(scope="session")
def one_scenario_path(womd_dir: Path) -> Path:
    """``motion_data_one_scenario.tfrecord``: scenario 637f20cafde22ff8."""
    return require_shared(womd_dir / "motion_data_one_scenario.tfrecord")


@pytest.fixture(scope="session")
def scenario_input_path(womd_dir: Path) -> Path:
    """``womd_scenario_input.tfrecord``: scenario ee519cf571686d19."""
    return require_shared(womd_dir / "womd_scenario_input.tfrecord")


@pytest.fixture(scope="session")
def one_example_path(womd_dir: Path) -> Path:
    """``motion_data_one_example.tfrecord``: scenario a3bb37c25ce56418 as a WOMD tf.Example."""
    return require_shared(womd_dir / "motion_data_one_example.tfrecord")


@pytest.fixture(scope="session")
def not_a_scenario_record() -> bytes:
    """A record that is neither a ``Scenario`` nor a WOMD tf.Example: another tf.Example."""
    from golfer.io.protos import example_pb2

    label = example_pb2.Feature(int64_list=example_pb2.Int64List(value=[3]))
    features = example_pb2.Features(feature={"image/class/label": label})
    return example_pb2.Example(features=features).SerializeToString()


@pytest.fixture(scope="session")
def metrics_golden_dir(womd_dir: Path) -> Path:
    return require_shared(womd_dir / "metrics_golden")


@pytest.fixture(scope="session")
def browser():  # type: ignore[no-untyped-def]
    """A headless Chromium (Playwright on the system binary); skips where there is none, fails
    instead under GOLFER_REQUIRE_BROWSER=1 (CI)."""
    from golfer.viz.browser import chromium, find_chromium

    path, why = find_chromium()
    if path is None:
        if os.environ.get("GOLFER_REQUIRE_BROWSER") == "1":
            pytest.fail(f"no browser for the browser tests: {why} (GOLFER_REQUIRE_BROWSER=1)")
        pytest.skip(f"no browser for the browser tests: {why}")
    with chromium() as b:
        yield b


@pytest.fixture
def page(browser):  # type: ignore[no-untyped-def]
    """A fresh 1200x800 page that records console errors and uncaught exceptions in
    ``page.errors`` (a list of strings)."""
    context = browser.new_context(viewport={"width": 1200, "height": 800})
    pg = context.new_page()
    errors: list[str] = []
    pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.errors = errors
    yield pg
    context.close()


@pytest.fixture(scope="session")
def quick_demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The output directory of one ``golfer demo --quick`` run (data, cache, run, predictions),
    shared by the end-to-end smoke test and the README test; read it, never write into it."""
    from golfer.cli.main import main

    out = tmp_path_factory.mktemp("demo") / "golfer-demo"
    assert main(["demo", "--quick", "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    return out
