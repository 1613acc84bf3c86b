"""Debian's Chromium driven by Playwright (no browser download is possible on these machines)."""

from __future__ import annotations

import contextlib
import shutil
import tempfile

from playwright.sync_api import sync_playwright

CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
    "--no-first-run", "--disable-sync", "--disable-quic", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
]


def chromium_path() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if not path:
        raise RuntimeError("Debian's chromium is not installed: `apt-get install chromium` (.ci/run does this)")
    return path


@contextlib.contextmanager
def launch_chromium():
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        browser = p.chromium.launch_persistent_context(
            profile, executable_path=chromium_path(), headless=True, args=CHROMIUM_ARGS, viewport={"width": 1280, "height": 800}
        )
        try:
            yield browser
        finally:
            browser.close()
