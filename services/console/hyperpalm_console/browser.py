"""The system's Chromium, headless, as the console's browser tests and ``hyperpalm bench
--console`` open it: Debian's ``chromium`` driven by Playwright, never a downloaded browser."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

# Without the background-networking flags Chromium keeps dialling Google's hosts, which a closed
# network refuses; --no-sandbox because CI runs as root.
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip


def chromium_path() -> Path:
    """``$HYPERPALM_CHROMIUM``, else ``chromium`` on the PATH, else Debian's /usr/bin/chromium
    (which may not exist: callers check)."""
    found = os.environ.get("HYPERPALM_CHROMIUM") or shutil.which("chromium")
    return Path(found or "/usr/bin/chromium")
