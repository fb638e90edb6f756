"""Atomic writes: the old file or the new one, never half of one, and no temporary left behind."""

from __future__ import annotations

from pathlib import Path

import pytest

from golfer.atomic import atomic_open, atomic_path, atomic_write_text


def test_write_creates_parents_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b.txt"
    atomic_write_text(target, "hello")
    assert target.read_text() == "hello"
    assert [p.name for p in target.parent.iterdir()] == ["b.txt"]


def test_failure_keeps_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "b.bin"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError, match="disk full"), atomic_open(target) as fh:
        fh.write(b"half of the new")
        raise RuntimeError("disk full")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["b.bin"]


def test_atomic_path_renames_only_on_success(tmp_path: Path) -> None:
    target = tmp_path / "c.png"
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_bytes(b"partial")
        raise KeyboardInterrupt
    assert not any(tmp_path.iterdir())
    with atomic_path(target) as tmp:
        tmp.write_bytes(b"whole")
    assert target.read_bytes() == b"whole"
    with pytest.raises(ValueError, match="mode"), atomic_open(target, "a"):
        pass


def test_permissions_follow_the_umask(tmp_path: Path) -> None:
    import os

    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "p.txt", "x")
    finally:
        os.umask(old)
    assert (tmp_path / "p.txt").stat().st_mode & 0o777 == 0o644


def test_temporaries_of_dead_processes_are_removed_live_ones_kept(tmp_path: Path) -> None:
    # Issue 17 (13): a SIGKILLed writer leaves its hidden .tmp file; the next write of the same
    # target removes it, but never the temporary of a writer that still runs.
    import subprocess

    from golfer.atomic import owner_tag

    target = tmp_path / "ckpt.pt"
    host = owner_tag().rpartition(".")[0]
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = tmp_path / f".ckpt.pt.{host}.{dead.pid}.0badc0de.tmp"
    live = tmp_path / f".ckpt.pt.{owner_tag()}.feedf00d.tmp"
    other_host = tmp_path / f".ckpt.pt.elsewhere.{dead.pid}.12345678.tmp"
    for p in (stale, live, other_host):
        p.write_bytes(b"x" * 100)
    atomic_write_text(target, "new")
    assert target.read_text() == "new"
    assert not stale.exists()
    assert live.exists() and other_host.exists()


def test_atomic_writes_never_touch_the_umask(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Issue 17 (13): reading the umask with os.umask(0) flips it for every thread for a moment.
    import os

    def refuse(mask: int) -> int:
        raise AssertionError("os.umask called")

    old = os.umask(0o027)
    try:
        monkeypatch.setattr(os, "umask", refuse)
        atomic_write_text(tmp_path / "a.txt", "x")
        from golfer.io.tfrecord import write_records

        write_records(tmp_path / "b.tfrecord", [b"r"])
    finally:
        monkeypatch.undo()
        os.umask(old)
    for name in ("a.txt", "b.tfrecord"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o640


def test_the_rename_is_preceded_by_an_fsync(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Issue 17 (13): atomic_path renamed data that might still be only in the page cache.
    import os

    events: list[str] = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (events.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(
        os, "replace", lambda a, b: (events.append("replace"), real_replace(a, b))[1]
    )
    with atomic_path(tmp_path / "x.png") as tmp:
        tmp.write_bytes(b"png")
    assert events[:2] == ["fsync", "replace"]
