"""Atomic file writes: a crash, a full disk or Ctrl-C leaves the old file or none, never half one.

Data goes to a temporary file in the target's directory (so the final rename stays on one file
system), is flushed to disk, and is then renamed over the target, and the directory entry is
flushed too; on any error the temporary file is removed.

A process killed with SIGKILL cannot remove its temporary file. Temporary names therefore carry
the host and process id (``.NAME.HOST.PID.RANDOM.tmp``), and the next atomic write of the same
target removes the temporaries of processes of this host that no longer run. Temporaries of live
processes (a concurrent writer) and of other hosts (a shared file system) are never touched.

The temporary file is created with mode 0o666 through ``os.open``, so the kernel applies the
process umask as for a plain ``open()``; the umask is never read or changed (changing it is not
thread-safe).
"""

from __future__ import annotations

import errno
import os
import re
import secrets
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

TMP_SUFFIX = ".tmp"


def _host() -> str:
    # Dots and dashes separate the fields of temporary names; keep the host name free of them.
    return re.sub(r"[^A-Za-z0-9_]", "_", socket.gethostname().split(".")[0]) or "host"


def owner_tag() -> str:
    """``HOST.PID`` of this process, as temporary names carry it."""
    return f"{_host()}.{os.getpid()}"


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` runs on this host (zombies count as alive)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    return True


def stale_owner(tag: str) -> bool:
    """Whether ``HOST.PID`` names a process of this host that no longer runs.

    A bare ``PID`` (names of golfer before host tags) counts as one of this host.
    """
    host, _, pid = tag.rpartition(".")
    return host in ("", _host()) and pid.isdigit() and not pid_alive(int(pid))


def remove_stale_temporaries(target: str | Path) -> list[Path]:
    """Remove temporaries of ``target`` left by dead processes of this host; returns them."""
    target = Path(target)
    pattern = re.compile(
        rf"^\.{re.escape(target.name)}\.(?P<tag>[A-Za-z0-9_]+\.\d+)\.[0-9a-f]+{re.escape(TMP_SUFFIX)}$"
    )
    removed: list[Path] = []
    try:
        entries = list(target.parent.iterdir())
    except OSError:
        return removed
    for entry in entries:
        match = pattern.match(entry.name)
        if match and stale_owner(match["tag"]):
            try:
                entry.unlink()
                removed.append(entry)
            except OSError:
                pass  # another cleaner got there first, or no permission: harmless
    return removed


def create_temporary(target: str | Path) -> tuple[int, Path]:
    """A new temporary file beside ``target`` (which must have an existing parent): (fd, path)."""
    target = Path(target)
    remove_stale_temporaries(target)
    for _ in range(100):
        name = f".{target.name}.{owner_tag()}.{secrets.token_hex(4)}{TMP_SUFFIX}"
        path = target.parent / name
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        return fd, path
    raise FileExistsError(f"{target}: cannot create a temporary file beside it")


def check_writable_target(target: Path) -> None:
    """:class:`OSError` naming the path when ``target`` is a folder or a parent is a file."""
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a directory, not a file", str(target))
    for parent in target.parents:
        if parent.exists():
            if not parent.is_dir():
                raise NotADirectoryError(errno.ENOTDIR, "is a file, not a directory", str(parent))
            break


def fsync_directory(path: str | Path) -> None:
    """Flush a directory's entries (a rename into it) to disk, where the platform allows it."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on directories; the rename is still atomic
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def commit_temporary(tmp: Path, target: Path) -> None:
    """Flush ``tmp`` to disk and rename it onto ``target``, then flush the directory."""
    _fsync_file(tmp)
    os.replace(tmp, target)
    fsync_directory(target.parent)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` when the block succeeds.

    For writers that insist on a file name (``torch.export.save``, image libraries).
    """
    target = Path(path)
    check_writable_target(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = create_temporary(target)
    os.close(fd)
    try:
        yield tmp
        commit_temporary(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextmanager
def atomic_open(path: str | Path, mode: str = "wb") -> Iterator[IO]:
    """Open a temporary file for writing (``"wb"`` or ``"w"``); on success fsync and rename it."""
    if mode not in ("wb", "w"):
        raise ValueError(f"atomic_open: mode must be 'wb' or 'w', got {mode!r}")
    with atomic_path(path) as tmp, open(tmp, mode) as fh:
        yield fh
        fh.flush()


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))
