"""What a planned mission's report shows first, in a real headless Chromium.

The committed example ``missions/single-tower`` (a 1 km fence around one tower) is
copied to a temporary folder, its report written there, and the whole folder moved
before it is opened offline: the towers come from the folder's ``scene.json`` and
plotly.js from the folder's one ``plotly.min.js``, so both must survive the move.
The inspected tower's pixels are found by hiding its trace and comparing screenshots;
they must cover a real share of the first view. The same measurement on the old
framing (the whole scene, plotly's default camera) must fall short, so the check can fail.
"""

from __future__ import annotations

import base64
import io
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from report_cdp import INSTALL_HINT, LOAD_TIMEOUT, CdpPage, HeadlessChromium, chromium_path

from gcs_planner.report.html import PLOTLY_JS, write_report

REPO = Path(__file__).resolve().parents[1]
VIEWPORT = (1280, 1000)
MIN_TOWER_HEIGHT = 0.30  #: share of the canvas height the inspected tower must span
GD = "document.getElementById('scene3d')"
CANVAS = "document.querySelector('#scene3d .gl-container canvas')"
FRAME = "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(() => r(true), 300))))"


@pytest.fixture(scope="module")
def moved(tmp_path_factory) -> Path:
    """The example's copy with its report written in place, then the whole folder moved:
    ``moved / "T1"`` (written once for the module: the browser's tests read it, and
    test_one_plotly_copy_per_folder adds a second report with shared assets to it)."""
    root = tmp_path_factory.mktemp("framing")
    folder = shutil.copytree(REPO / "missions" / "single-tower", root / "planned" / "T1")
    write_report(folder, folder / "report.html")
    return Path(shutil.move(str(root / "planned"), str(root / "moved")))


@pytest.fixture(scope="module")
def page(moved):
    binary = chromium_path()
    if binary is None:
        pytest.fail(INSTALL_HINT)
    chrome = HeadlessChromium(binary, *VIEWPORT)
    cdp = None
    try:
        cdp = CdpPage(chrome.page_ws_url())
        for domain in ("Page", "Runtime", "Network"):
            cdp.send(f"{domain}.enable")
        cdp.send("Network.emulateNetworkConditions", offline=True, latency=0, downloadThroughput=-1,
                 uploadThroughput=-1)
        cdp.send("Emulation.setDeviceMetricsOverride", width=VIEWPORT[0], height=VIEWPORT[1],
                 deviceScaleFactor=1, mobile=False)
        cdp.send("Page.navigate", url=(moved / "T1" / "report.html").as_uri())
        assert cdp.wait_for("window.reportReady === true", LOAD_TIMEOUT), \
            "the moved report never became ready (plotly.min.js not loaded?)"
        cdp.evaluate(f"{CANVAS}.scrollIntoView({{block: 'start'}})")
        cdp.evaluate(FRAME)
        yield cdp
    finally:
        if cdp is not None:
            cdp.close()
        chrome.close()


def _shot(page: CdpPage) -> np.ndarray:
    rect = page.evaluate(f"(() => {{ const r = {CANVAS}.getBoundingClientRect();"
                         " return [r.left, r.top, Math.min(r.right, innerWidth), Math.min(r.bottom, innerHeight)]; })()")
    png = base64.b64decode(page.send("Page.captureScreenshot", format="png")["data"])
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB").crop(tuple(int(v) for v in rect)), int)


def _inspected_tower_height(page: CdpPage) -> float:
    """Share of the canvas height spanned by the pixels the inspected tower draws."""
    idx = page.evaluate(f"{GD}.data.map((t, i) => [t.meta, t.line && t.line.color, i])"
                        ".filter(a => a[0] === 'tower' && a[1] === '#333333').map(a => a[2])")
    assert idx, "no inspected-tower trace in the 3-D view"
    with_tower = _shot(page)
    page.evaluate(f"Plotly.restyle({GD}, {{visible: false}}, {idx}).then(() => {FRAME})")
    without = _shot(page)
    page.evaluate(f"Plotly.restyle({GD}, {{visible: true}}, {idx}).then(() => {FRAME})")
    rows = np.flatnonzero((np.abs(with_tower - without).sum(axis=2) > 60).any(axis=1))
    return 0.0 if not len(rows) else (rows[-1] - rows[0] + 1) / with_tower.shape[0]


def test_towers_come_from_the_moved_folder(page):
    metas = page.evaluate(f"{GD}.data.map(t => t.meta)")
    assert "tower" in metas and "ground" in metas, metas
    assert "fence" in metas  # still in the scene, only outside the first view
    assert page.evaluate("[...document.scripts].some(s => s.src.endsWith('/T1/plotly.min.js'))")
    assert "towers and wires are not drawn" not in page.evaluate("document.body.innerText")


def test_first_view_frames_the_inspected_tower(page):
    share = _inspected_tower_height(page)
    assert share >= MIN_TOWER_HEIGHT, f"the inspected tower spans {share:.0%} of the view's height"


def test_equal_axis_scales(page):
    layout = page.evaluate(f"(() => {{ const s = {GD}._fullLayout.scene; return [s.aspectratio,"
                           " s.xaxis.range, s.yaxis.range, s.zaxis.range]; })()")
    ratio, *ranges = layout
    metres_per_unit = [(r[1] - r[0]) / ratio[k] for k, r in zip("xyz", ranges)]
    assert max(metres_per_unit) == pytest.approx(min(metres_per_unit), rel=1e-6)


def test_the_old_framing_fails_the_check(page):
    """Runs last: the whole-scene view of plotly's default camera leaves the tower a dot."""
    page.evaluate(f"Plotly.relayout({GD}, {{'scene.aspectmode': 'data', 'scene.camera.eye': "
                  "{x: 1.25, y: 1.25, z: 1.25}, 'scene.camera.center': {x: 0, y: 0, z: 0}})"
                  f".then(() => {FRAME})")
    assert _inspected_tower_height(page) < MIN_TOWER_HEIGHT


def test_one_plotly_copy_per_folder(moved):
    folder = moved / "T1"  # its report.html written in place (the fixture)
    write_report(folder, folder / "flight" / "report.html", assets=folder)
    page = (folder / "flight" / "report.html").read_text()
    assert f'src="../{PLOTLY_JS}"' in page
    assert sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*.js")) == [PLOTLY_JS]
    assert (folder / "report.html").stat().st_size < 2_000_000  # plotly.js (4.6 MB) not inlined
