"""The report stays small: palette PNGs inline, plotly.js linked, not inlined (issue 17)."""

from __future__ import annotations

import base64
import io
import re

from PIL import Image
from report_samples import write_sample_mission_dir

from gcs_planner.report.data import load_report_data
from gcs_planner.report.html import PLOTLY_JS, write_page
from gcs_planner.report.pngs import png_bytes, report_figures


def test_inline_figures_are_palette_pngs_and_smaller(tmp_path):
    data = load_report_data(write_sample_mission_dir(tmp_path / "m"))
    page = write_page(data, tmp_path / "m" / "report.html").read_text()
    urls = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(urls) == len(report_figures(data)) == 3
    inline = [base64.b64decode(u) for u in urls]
    assert all(Image.open(io.BytesIO(b)).mode == "P" for b in inline)
    full = [png_bytes(f) for _, f in report_figures(data)]
    assert sum(map(len, inline)) < 0.5 * sum(map(len, full))
    assert f'src="{PLOTLY_JS}"' in page and len(page) < 1_000_000
