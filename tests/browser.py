"""Pages in a real browser: Debian's headless Chromium driven by Playwright (``playwright``'s
Python package, pointed at ``/usr/bin/chromium``; it never downloads a browser of its own).

:func:`chromium` starts the browser for a test, or skips the test with the reason where
Chromium or Playwright is missing; under CI (``CI=true``), where ``.ci/run`` installs Chromium,
it fails instead, so a broken install cannot pass silently. :class:`Page` records what the
browser reports (console errors, uncaught exceptions, failed requests, HTTP errors) and reads
the page's images and screenshots.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

#: Debian's package ``chromium`` installs it here (``.ci/run`` installs it).
CHROMIUM = os.environ.get("QUADARM_CHROMIUM", "/usr/bin/chromium")

#: The flags Chromium needs on a machine with no screen, no GPU and a closed network, as root.
FLAGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)

#: Requests a browser makes on its own, not the page: their failure is not the page's error.
BROWSER_OWN = ("/favicon.ico",)


def _missing(reason: str) -> None:
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(f"{reason} (CI=true: .ci/run installs it; a browser test must not skip)")
    pytest.skip(reason)


@dataclass
class Page:
    """One open page and what the browser reported while it loaded and ran."""

    page: Any
    errors: list[str] = field(default_factory=list)

    def goto(self, url: str, settle_s: float = 0.0) -> None:
        self.page.goto(url, wait_until="load")
        self.page.wait_for_load_state("networkidle")
        if settle_s:
            time.sleep(settle_s)

    def images(self) -> list[dict[str, Any]]:
        """Every ``<img>``: its alt text, whether it finished loading and its decoded size."""
        return self.page.evaluate(
            "Array.from(document.images).map(i => ({alt: i.alt, complete: i.complete, "
            "width: i.naturalWidth, height: i.naturalHeight}))"
        )

    def screenshot(self, full_page: bool = False) -> np.ndarray:
        """The page as an RGB array (rows × columns × 3, 0 … 255)."""
        from PIL import Image

        png = self.page.screenshot(full_page=full_page, type="png")
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


@contextmanager
def chromium(width: int = 1000, height: int = 700) -> Iterator[Page]:
    """A fresh headless Chromium (its own empty profile) with one page; skips or fails (CI)
    where Chromium or Playwright is missing."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("Playwright is not installed (pip install playwright; the [dev] extra has it)")
    if not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)):
        _missing(f"Chromium is not at {CHROMIUM} (apt-get install chromium)")
    profile = tempfile.mkdtemp(prefix="quadarm-chromium-")
    try:
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(
                profile,
                executable_path=CHROMIUM,
                headless=True,
                args=list(FLAGS),
                viewport={"width": width, "height": height},
            )
            try:
                page = Page(ctx.new_page())
                _listen(page)
                yield page
            finally:
                ctx.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def _own(url: str) -> bool:
    return any(url.endswith(p) for p in BROWSER_OWN)


def _listen(p: Page) -> None:
    def console(msg: Any) -> None:
        # Chromium words a failed load ("Failed to load resource: … 404") without its URL:
        # ``response`` and ``requestfailed`` report the same failure with it, so they judge it
        if msg.type == "error" and not msg.text.startswith("Failed to load resource"):
            p.errors.append(f"console: {msg.text} ({(msg.location or {}).get('url', '')})")

    def response(resp: Any) -> None:
        if resp.status >= 400 and not _own(resp.url):
            p.errors.append(f"HTTP {resp.status}: {resp.url}")

    def failed(req: Any) -> None:
        if not _own(req.url):
            p.errors.append(f"request failed: {req.url} ({req.failure})")

    p.page.on("console", console)
    p.page.on("pageerror", lambda exc: p.errors.append(f"uncaught: {exc}"))
    p.page.on("requestfailed", failed)
    p.page.on("response", response)
