"""DEM terrain (issue 15 item 5): a ridge between home and the tower that only a DEM shows.

The DEM is generated here: a GeoTIFF (rasterio) holding an east-west ridge 45 m high,
100 m south of the tower, and an SRTM .hgt tile of known heights. The plan is checked
against the ridge's own formula, not against the planner's ground lookup.
"""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from gcs_planner.app.plan import plan_site
from gcs_planner.config import load_site
from gcs_planner.errors import ConfigError
from gcs_planner.scene.dem import read_dem

rasterio = pytest.importorskip("rasterio", reason="GeoTIFF DEMs need rasterio (extra 'dem')")

TOWER = (28.2012, 112.9386)
HOME = (28.2012 - 0.0018, 112.9386)  # 200 m south of the tower: the ridge is between
BASE, RIDGE_H, RIDGE_N, RIDGE_W = 86.0, 45.0, -100.0, 15.0  # m AMSL, m, m north, m


def ridge_amsl(north_m):
    """The ground the DEM holds, as a formula (north of the tower, m)."""
    return BASE + RIDGE_H * np.exp(-((np.asarray(north_m) - RIDGE_N) / RIDGE_W) ** 2)


def _write_dem(path):
    from rasterio.transform import from_origin

    res = 0.00005  # deg, ~5.5 m
    lat0, lon0 = TOWER[0] + 0.003, TOWER[1] - 0.003
    n = int(0.006 / res) + 1
    lats = lat0 - res * (np.arange(n) + 0.5)
    z = ridge_amsl((lats - TOWER[0]) * 110_800.0)  # m per deg of latitude at 28 deg
    with rasterio.open(path, "w", driver="GTiff", height=n, width=n, count=1, dtype="float32",
                       crs="EPSG:4326", transform=from_origin(lon0, lat0, res, res)) as ds:
        ds.write(np.repeat(z[:, None], n, axis=1).astype("float32"), 1)


def _site_text(extra=""):
    return (f"name: ridge\nhome: {{lat: {HOME[0]}, lon: {HOME[1]}, alt: {BASE}}}\n"
            f"towers:\n  - {{id: T1, type: JG3, height: 36.0, lat: {TOWER[0]}, lon: {TOWER[1]},"
            f" ground_alt: {BASE}, heading: 90.0}}\n"
            "inspection: {targets: [whole], standoff: 6.0}\n" + extra)


@pytest.fixture(scope="module")
def sites(tmp_path_factory):
    d = tmp_path_factory.mktemp("ridge")
    _write_dem(d / "ridge.tif")
    (d / "flat.yaml").write_text(_site_text())
    (d / "dem.yaml").write_text(_site_text("terrain: {dem: ridge.tif}\n"))
    return d


def _lowest_agl(output):
    """Lowest height of the flown path above the ridge formula (m), sampled every 0.5 m."""
    frame, low = output.route.frame, np.inf
    for leg in output.route.legs:
        pts = np.asarray(leg.path, float)
        for a, b in zip(pts[:-1], pts[1:]):
            n = max(2, int(np.linalg.norm(b - a) / 0.5) + 1)
            seg = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
            geo = frame.points_to_geodetic(seg)
            north = (geo[:, 0] - TOWER[0]) * 110_800.0
            low = min(low, float(np.min(geo[:, 2] - ridge_amsl(north))))
    return low


def test_a_ridge_in_the_dem_changes_the_plan(sites):
    flat = plan_site(load_site(sites / "flat.yaml"))
    dem_site = load_site(sites / "dem.yaml")
    with_dem = plan_site(dem_site)
    clearance = dem_site.safety.ground_clearance
    # without the DEM the take-off leg runs into the ridge; with it, it clears the ground
    assert _lowest_agl(flat) < 0.0
    assert _lowest_agl(with_dem) >= clearance - 0.3  # 0.3: the DEM's 5.5 m cells, bilinear
    assert flat.summary["terrain"] == "interpolated"
    assert with_dem.summary["terrain"] == {"dem": "ridge.tif"}


def test_validate_says_where_the_terrain_comes_from(sites):
    from gcs_planner.cli.site import validate

    out = CliRunner().invoke(validate, [str(sites / "flat.yaml"), "--no-scene"])
    assert out.exit_code == 0, out.output
    assert "terrain: interpolated from the tower bases and home" in out.output
    out = CliRunner().invoke(validate, [str(sites / "dem.yaml")])
    assert out.exit_code == 0, out.output
    assert f"terrain: DEM {sites / 'ridge.tif'}" in out.output
    assert "warning: tower" not in out.output  # the base matches the DEM
    high = sites / "high.yaml"
    high.write_text(_site_text("terrain: {dem: ridge.tif}\n").replace(
        f"ground_alt: {BASE}", "ground_alt: 96.0"))
    out = CliRunner().invoke(validate, [str(high)])
    assert "warning: tower T1: ground_alt 96.0 m, the DEM gives 86.0 m there" in out.output


def test_dem_ground_follows_the_ridge_formula(sites):
    from gcs_planner.scene.build import build_scene

    scene = build_scene(load_site(sites / "dem.yaml"))
    y = np.linspace(20.0, 350.0, 331)  # ENU north of home, across the ridge to the tower
    z = scene.ground_z(np.zeros_like(y), y)
    frame = scene.frame
    geo = frame.points_to_geodetic(np.column_stack([np.zeros_like(y), y, z]))
    want = ridge_amsl((geo[:, 0] - TOWER[0]) * 110_800.0)
    # bilinear over 5.5 m cells of a ridge sloping up to 2.4 m per m: within 2 m on the
    # flanks, and the crest where the formula puts it
    assert np.max(np.abs(geo[:, 2] - want)) < 2.0
    assert geo[np.argmax(z), 2] == pytest.approx(BASE + RIDGE_H, abs=2.0)
    assert float(np.max(want)) == pytest.approx(BASE + RIDGE_H, abs=0.1)


def test_srtm_hgt_tile_is_read_with_its_corner_and_rows_north_to_south(tmp_path):
    n = 1201
    rows = np.arange(n, dtype=">i2")[:, None] * np.ones((1, n), dtype=">i2")  # 0 at north edge
    rows[5, 7] = -32768  # a void
    path = tmp_path / "N28E112.hgt"
    rows.astype(">i2").tofile(path)
    dem = read_dem(path)
    lat = 29.0 - 100.0 / (n - 1)  # row 100
    assert dem.sample(np.array([112.5]), np.array([lat]))[0] == pytest.approx(100.0)
    assert dem.sample(np.array([112.5]), np.array([28.0]))[0] == pytest.approx(n - 1)
    assert np.isnan(dem.sample(np.array([112.0 + 7 / (n - 1)]), np.array([29.0 - 5 / (n - 1)]))[0])
    assert np.isnan(dem.sample(np.array([111.9]), np.array([28.5]))[0])  # outside the tile


@pytest.mark.parametrize("dem, pattern", [
    ("missing.tif", r"terrain\.dem: DEM file .*missing\.tif' not found"),
    ("bad.hgt", r"terrain\.dem: .*bad\.hgt: SRTM file name must give its south-west corner"),
    ("ridge.txt", r"terrain\.dem: .*not supported, expected a GeoTIFF"),
])
def test_bad_dem_is_one_line_config_error(sites, tmp_path, dem, pattern):
    (tmp_path / "bad.hgt").write_bytes(b"\0\0" * 16)
    (tmp_path / "ridge.txt").write_text("x")
    site = tmp_path / "s.yaml"
    site.write_text(_site_text(f"terrain: {{dem: {dem}}}\n"))
    with pytest.raises(ConfigError, match=pattern) as info:
        load_site(site)
    assert "\n" not in str(info.value)


def test_a_dem_that_misses_the_site_is_an_error(sites, tmp_path):
    from gcs_planner.scene.build import build_scene

    far = _site_text("terrain: {dem: " + str(sites / "ridge.tif") + "}\n").replace(
        str(TOWER[1]), "112.9486").replace(str(HOME[1]), "112.9486")
    site = tmp_path / "far.yaml"
    site.write_text(far)
    with pytest.raises(ConfigError, match=r"ridge\.tif: no height at lat .* expected a DEM "
                                          r"covering the whole site"):
        build_scene(load_site(site))
