"""One progress display for every long step: a bar on a terminal, plain lines in a log."""

from __future__ import annotations

import io
import re
import time

from golfer.progress import Progress, progress


class _Log(io.StringIO):
    def isatty(self) -> bool:
        return False


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_log_form_writes_plain_lines_while_working_and_a_last_line() -> None:
    out = _Log()
    items = list(progress(range(4), desc="work", unit="item", stream=out, interval_s=0.05))
    assert items == [0, 1, 2, 3]
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()  # readable in a log file
    assert re.fullmatch(r"work: done, 4 items in \d+\.\d s", lines[-1])


def test_one_long_item_still_shows_it_is_alive() -> None:
    # `viz --gif` printed nothing for 53 s (issue 15, point 3): lines come from a timer thread.
    out = _Log()
    with Progress(total=2, desc="viz", unit="scenario", stream=out, interval_s=0.02) as bar:
        bar.set_postfix(frames=7)
        time.sleep(0.2)
        bar.update(1)
    lines = out.getvalue().splitlines()
    assert len(lines) >= 3
    assert lines[0].startswith("viz: 0/2 scenarios (0%)") and "frames=7" in lines[0]
    assert lines[-1].startswith("viz: done, 1 scenario in")


def test_line_counts_rate_and_total() -> None:
    bar: Progress[None] = Progress(total=10, desc="d", unit="step", initial=4, stream=_Log())
    bar.update(1)
    text = bar.line()
    assert text.startswith("d: 5/10 steps (50%), ") and "steps/s" in text
    bar.close()


def test_terminal_form_is_a_bar_and_disabled_is_silent() -> None:
    term = _Terminal()
    list(progress(range(3), desc="bar", stream=term, interval_s=0.01))
    assert "\r" in term.getvalue() and "3/3" in term.getvalue()
    quiet = _Log()
    list(progress(range(3), desc="quiet", stream=quiet, enabled=False, interval_s=0.01))
    assert quiet.getvalue() == ""
