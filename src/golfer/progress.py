"""Progress of long work, the same for every command: a bar on a terminal, lines in a log.

On a terminal, :func:`progress` draws a tqdm bar on stderr. Elsewhere (a log file, a pipe, CI)
a bar's carriage returns make unreadable logs, so it writes one plain line every
``interval_s`` seconds while work goes on, from a background thread so that one long item (a
GIF, a big file) still shows that it is alive, and a last line with the count and the time when
it ends::

    viz: 3/10 scenarios (30%), 0.4 scenarios/s, 7 s elapsed
    viz: done, 10 scenarios in 24.1 s

``enabled=False`` (``--no-progress`` of every command) shows nothing. Only rank 0 of a
distributed run should enable it.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import IO, Any, Generic, TypeVar

T = TypeVar("T")

DEFAULT_INTERVAL_S = 10.0


class Progress(Generic[T]):
    """A progress display; iterate over it, or call :meth:`update` and :meth:`close`.

    Args:
        iterable: items to pass through (optional).
        total: expected number of items (``None``: unknown; ``len(iterable)`` when it has one).
        desc: what is being done, the start of every line (``"simulate"``).
        unit: what is counted, singular (``"scenario"``).
        enabled: ``False`` shows nothing.
        stream: where to write (default ``sys.stderr``).
        terminal: force the terminal (bar) or log (lines) form; default: ``stream.isatty()``.
        interval_s: seconds between two plain lines.
    """

    def __init__(
        self,
        iterable: Iterable[T] | None = None,
        *,
        total: int | None = None,
        desc: str,
        unit: str = "it",
        initial: int = 0,
        enabled: bool = True,
        stream: IO[str] | None = None,
        terminal: bool | None = None,
        interval_s: float = DEFAULT_INTERVAL_S,
    ) -> None:
        self._iterable = iterable
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)  # type: ignore[arg-type]
        self.total = total
        self.desc = desc
        self.unit = unit
        self.count = initial
        self._initial = initial
        self.enabled = enabled
        self._stream = stream if stream is not None else sys.stderr
        isatty = getattr(self._stream, "isatty", None)
        self.terminal = bool(isatty and isatty()) if terminal is None else terminal
        self.interval_s = interval_s
        self._postfix: dict[str, Any] = {}
        self._start = time.perf_counter()
        self._lock = threading.Lock()
        self._closed = False
        self._bar: Any = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if not enabled:
            return
        if self.terminal:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                initial=initial,
                desc=desc,
                unit=unit,
                file=self._stream,
                dynamic_ncols=True,
            )
        elif interval_s > 0:
            self._thread = threading.Thread(target=self._tick, name=f"progress-{desc}", daemon=True)
            self._thread.start()

    # --- counting ----------------------------------------------------------------------
    def __iter__(self) -> Iterator[T]:
        if self._iterable is None:
            raise TypeError("Progress: nothing to iterate over (use update())")
        try:
            for item in self._iterable:
                yield item
                self.update(1)
        finally:
            self.close()

    def update(self, n: int = 1) -> None:
        """``n`` more items done."""
        with self._lock:
            self.count += n
        if self._bar is not None:
            self._bar.update(n)

    def set_postfix(self, **values: Any) -> None:
        """Values shown after the count (``loss=0.31``), in the bar and in every line."""
        self._postfix = values
        if self._bar is not None:
            self._bar.set_postfix(values, refresh=False)

    def close(self) -> None:
        """End the display; in the log form, write the last line (count and time)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self._bar is not None:
            self._bar.close()
        elif self.enabled:
            elapsed = time.perf_counter() - self._start
            self._write(f"{self.desc}: done, {self._units(self.count)} in {elapsed:.1f} s")

    def __enter__(self) -> Progress[T]:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- the log form ------------------------------------------------------------------
    def line(self) -> str:
        """The current state as one line (what the log form writes)."""
        elapsed = time.perf_counter() - self._start
        with self._lock:
            count = self.count
        text = f"{self.desc}: "
        if self.total:
            text += f"{count}/{self._units(self.total)} ({100.0 * count / self.total:.0f}%)"
        else:
            text += self._units(count)
        done = count - self._initial
        if done > 0 and elapsed > 0:
            text += f", {done / elapsed:.3g} {self.unit}s/s"
        text += f", {elapsed:.0f} s elapsed"
        if self._postfix:
            text += ", " + ", ".join(f"{k}={v}" for k, v in self._postfix.items())
        return text

    def _units(self, n: int) -> str:
        return f"{n} {self.unit}" + ("" if n == 1 else "s")

    def _tick(self) -> None:
        while not self._stop.wait(self.interval_s):
            self._write(self.line())

    def _write(self, text: str) -> None:
        try:
            self._stream.write(text + "\n")
            self._stream.flush()
        except (OSError, ValueError):  # a closed stream must not kill the work
            pass


def progress(
    iterable: Iterable[T] | None = None,
    *,
    total: int | None = None,
    desc: str,
    unit: str = "it",
    initial: int = 0,
    enabled: bool = True,
    stream: IO[str] | None = None,
    interval_s: float = DEFAULT_INTERVAL_S,
) -> Progress[T]:
    """A :class:`Progress` on stderr: a bar on a terminal, plain lines otherwise."""
    return Progress(
        iterable,
        total=total,
        desc=desc,
        unit=unit,
        initial=initial,
        enabled=enabled,
        stream=stream,
        interval_s=interval_s,
    )
