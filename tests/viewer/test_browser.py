"""The viewer in a real browser: headless Chromium (Debian's package, driven by Playwright's Python
package) opens ``aerial-print view`` on the small run, finds the chunks, a toolpath layer, the UAVs and
the beads in the client's scene graph, moves the time slider and takes a screenshot that is not blank.

Set ``AERIAL_PRINT_SCREENSHOT=path.png`` to keep the screenshot (the README's was taken so)."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH (apt-get install chromium;"
                                                          " .ci/run installs it)")

NODES = ("/chunks/chunk_0", "/chunks/chunk_1", "/toolpath/extrusion", "/toolpath/travel", "/fleet/uav_0",
         "/fleet/arm_1", "/beads/bin_0")
TREE = "() => window.__viserSceneTree ? Object.keys(window.__viserSceneTree.getState()) : []"
VISIBLE = "(name) => window.__viserSceneTree.getState()[name].visibility"


def test_viewer_in_chromium(run_dir, tmp_path) -> None:
    import imageio.v2 as imageio
    from playwright.sync_api import sync_playwright

    from aerial_print_env.viewer.app import address, open_view
    from aerial_print_env.viewer.run import load_run

    run = load_run(run_dir / "sim")
    assert run.beads is not None and len(run.beads["time"]) > 0
    server, view = open_view(run, port=0)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=[
                "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            page.goto(address(server))
            page.wait_for_function(f"() => ({TREE})().includes('/beads/current')", timeout=90_000)
            tree = set(page.evaluate(TREE))
            assert set(NODES) <= tree, sorted(set(NODES) - tree)
            assert page.evaluate(VISIBLE, "/beads/bin_0") or page.evaluate(VISIBLE, "/beads/current")

            # the time slider to its start (keyboard on the slider's thumb): no bead is laid yet
            thumbs = page.get_by_role("slider")
            time_thumb = thumbs.nth(thumbs.count() - 1)
            assert float(time_thumb.get_attribute("aria-valuenow")) == pytest.approx(view.slider.max)
            time_thumb.focus()
            time_thumb.press("Home")
            page.wait_for_function(f"() => !({VISIBLE})('/beads/bin_0') && !({VISIBLE})('/beads/current')",
                                   timeout=60_000)
            assert view.time == 0.0
            # and back to the end: the beads are back
            time_thumb.press("End")
            page.wait_for_function(f"() => ({VISIBLE})('/beads/bin_0') || ({VISIBLE})('/beads/current')",
                                   timeout=60_000)
            close = page.locator("button.mantine-Notification-closeButton")
            if close.count():
                close.first.click()
            page.wait_for_timeout(1500)
            shot = tmp_path / "viewer.png"
            page.screenshot(path=str(shot))
            browser.close()
    finally:
        server.stop()
    img = imageio.imread(shot)[..., :3].astype(int)
    background = np.median(img.reshape(-1, 3), axis=0)
    differs = np.abs(img - background).sum(axis=2) > 30
    assert differs.mean() > 0.01, f"the screenshot is blank ({differs.mean():.4f} of the pixels differ)"
    if os.environ.get("AERIAL_PRINT_SCREENSHOT"):
        shutil.copy(shot, os.environ["AERIAL_PRINT_SCREENSHOT"])
