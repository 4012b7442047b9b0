"""The console open in headless Chromium for a whole bench run, as an operator has it.

``python -m hyperpalm_tools.bench_browser URL --out FILE`` opens the page, waits for it to go
live, keeps it open and visible until SIGTERM, then writes what the page received as JSON:
frames per camera view and how long it took to go live. Needs the console's ``test`` extra
(Playwright) and the system's Chromium; exits 2 with a one-line reason without them.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

FRAMES_JS = (
    "() => Object.fromEntries(['hand', 'robot'].map(c => "
    "[c, Number(document.getElementById(c + '-img').dataset.frames || 0)]))"
)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hyperpalm_tools.bench_browser")
    p.add_argument("url")
    p.add_argument("--out", required=True, type=Path, help="where to write the JSON result")
    args = p.parse_args(argv)
    try:
        from playwright.sync_api import sync_playwright

        from hyperpalm_console.browser import CHROMIUM_ARGS, chromium_path
    except ImportError as e:
        print(f"bench --console needs the console's test extra (playwright): {e}", file=sys.stderr)
        return 2
    chromium = chromium_path()
    if not chromium.is_file():
        print(f"bench --console needs Chromium at {chromium} (apt-get install chromium)")
        return 2
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    result: dict[str, Any] = {}
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(chromium), args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            t0 = time.monotonic()
            page.goto(args.url)
            page.wait_for_selector("#conn[data-state=live]", timeout=60_000)
            result["live_after_s"] = round(time.monotonic() - t0, 2)
            start = page.evaluate(FRAMES_JS)
            t1 = time.monotonic()
            args.out.write_text(json.dumps(result) + "\n")  # the bench waits for this file
            print("console page live", flush=True)
            while not stop.wait(0.5):
                pass
            end = page.evaluate(FRAMES_JS)
            span = time.monotonic() - t1
            result["frames_shown"] = {c: end[c] - start[c] for c in end}
            result["fps_shown"] = {c: round((end[c] - start[c]) / span, 2) for c in end}
        finally:
            browser.close()
    args.out.write_text(json.dumps(result) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
