"""Takes the README's screenshot of ``aerial-print view`` on a run folder, in headless Chromium.

    python docs/viewer_screenshot.py out/demo docs/img/viewer_demo.png [--time S]

The view is served on a free local port, opened in Debian's chromium through Playwright (as the
browser test does), left at the end of the print (or at ``--time``) and saved as a PNG.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from aerial_print_env.viewer.app import address, open_view
from aerial_print_env.viewer.run import load_run

TREE = "() => window.__viserSceneTree ? Object.keys(window.__viserSceneTree.getState()) : []"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--time", type=float, default=None, help="time slider position, s (default: the end)")
    ap.add_argument("--size", type=int, nargs=2, default=(1400, 850), metavar=("W", "H"))
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("no chromium on PATH (apt-get install chromium)")
    server, view = open_view(load_run(args.run_dir), port=0)
    try:
        if args.time is not None:
            view.set_time(args.time)
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=[
                "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
            page = browser.new_page(viewport={"width": args.size[0], "height": args.size[1]})
            page.goto(address(server))
            page.wait_for_function(f"() => ({TREE})().some(n => n.startsWith('/beads'))", timeout=180_000)
            close = page.locator("button.mantine-Notification-closeButton")
            if close.count():
                close.first.click()
            page.wait_for_timeout(3000)
            page.screenshot(path=str(args.png))
            browser.close()
    finally:
        server.stop()
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
