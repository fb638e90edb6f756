"""Headless Chromium for checking golfer's web pages (the viewer, the report) in a real browser.

Playwright for Python drives the system's Chromium (Debian: ``apt-get install -y chromium``);
Playwright's own browser downloads are never used. Both are optional: :func:`find_chromium` says
why a browser is unavailable instead of raising.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from golfer.errors import MissingDependencyError

CHROMIUM_ARGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)
"""Flags of a quiet, offline, software-rendering headless Chromium (root may not sandbox)."""

_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser")


def find_chromium() -> tuple[str | None, str]:
    """(path to a Chromium binary, "") or (None, why not) when Playwright or the binary is absent.

    ``GOLFER_CHROMIUM`` overrides the binary's path.
    """
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return None, "Playwright for Python is not installed (pip install playwright)"
    explicit = os.environ.get("GOLFER_CHROMIUM")
    for path in (explicit,) if explicit else _CANDIDATES:
        if path and os.path.exists(path):
            return path, ""
    found = shutil.which("chromium")
    if found:
        return found, ""
    return None, "no Chromium binary (Debian: apt-get install -y chromium)"


@contextmanager
def chromium() -> Iterator[Any]:
    """A headless Playwright ``Browser`` on the system Chromium, closed on exit.

    Raises:
        MissingDependencyError: no Playwright or no Chromium binary.
    """
    path, why = find_chromium()
    if path is None:
        raise MissingDependencyError(why)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=path, args=list(CHROMIUM_ARGS))
        try:
            yield browser
        finally:
            browser.close()
