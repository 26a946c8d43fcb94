"""A digital elevation model (DEM) as the site's ground: GeoTIFF (rasterio) or SRTM ``.hgt``.

``terrain: {dem: FILE}`` in a site replaces the ground interpolated from the tower bases
and home (:class:`gcs_planner.scene.terrain.Terrain`) by heights sampled from the DEM: the
ground obstacle, the clearance above ground and the take-off/transit heights all follow
it, so a ridge between two towers is seen.

Formats:

* GeoTIFF (``.tif`` / ``.tiff``) read with rasterio, band 1, in any CRS rasterio knows
  (query points are transformed to it); heights in metres AMSL; the nodata value and
  NaN are holes.
* SRTM ``.hgt``: a square of big-endian int16 heights (m, EGM96 geoid), 1201 x 1201 (3")
  or 3601 x 3601 (1"), rows north to south, the file name giving the south-west corner
  (``N28E112.hgt``); samples lie on the degree lines (pixel-is-point); -32768 is a void.

Heights are bilinear between sample centres. A query outside the DEM or next to a hole
is an error naming the file: the ground must not be guessed under a DEM.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs_planner.errors import ConfigError
from gcs_planner.geo import LocalFrame
from gcs_planner.scene.sweep.ground import grid_z
from gcs_planner.scene.terrain import sample_grid

HGT_VOID = -32768
_HGT_NAME = re.compile(r"^([NS])(\d{2})([EW])(\d{3})$", re.IGNORECASE)


@dataclass(frozen=True)
class Dem:
    """Heights on a regular grid: sample (row i, column j) at ``(x0 + j*dx, y0 + i*dy)``.

    ``x``/``y`` are the raster's CRS coordinates (lon/lat for geographic data);
    ``crs`` is None for plain WGS 84 lon/lat (SRTM), else what rasterio gave.
    """

    source: str
    heights: np.ndarray  #: (ny, nx) m AMSL, NaN for holes
    x0: float  #: x of the first column's sample centre
    y0: float  #: y of the first row's sample centre
    dx: float
    dy: float  #: negative for north-up rasters
    crs: object | None = None

    def sample(self, lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
        """Bilinear heights at WGS 84 lon/lat (deg); NaN outside or next to a hole."""
        x, y = np.asarray(lon, float).ravel(), np.asarray(lat, float).ravel()
        if self.crs is not None:
            from rasterio.warp import transform

            xs, ys = transform("EPSG:4326", self.crs, x.tolist(), y.tolist())
            x, y = np.asarray(xs, float), np.asarray(ys, float)
        ny, nx = self.heights.shape
        fj, fi = (x - self.x0) / self.dx, (y - self.y0) / self.dy
        inside = (fj >= 0) & (fj <= nx - 1) & (fi >= 0) & (fi <= ny - 1)
        j = np.clip(np.floor(fj).astype(int), 0, nx - 2)
        i = np.clip(np.floor(fi).astype(int), 0, ny - 2)
        tj, ti = np.clip(fj - j, 0, 1), np.clip(fi - i, 0, 1)
        h = self.heights
        z = ((1 - ti) * ((1 - tj) * h[i, j] + tj * h[i, j + 1])
             + ti * ((1 - tj) * h[i + 1, j] + tj * h[i + 1, j + 1]))
        return np.where(inside, z, np.nan).reshape(np.shape(lon))


def read_dem(path: str | Path) -> Dem:
    """Read a GeoTIFF or SRTM .hgt file; ConfigError("file: reason") when it cannot be used."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".hgt":
        return _read_hgt(p)
    if suffix in (".tif", ".tiff"):
        return _read_geotiff(p)
    raise ConfigError(str(p), None, f"DEM format {suffix or 'without suffix'!r} is not supported, "
                      "expected a GeoTIFF (.tif) or an SRTM .hgt file")


def _read_hgt(p: Path) -> Dem:
    m = _HGT_NAME.match(p.stem)
    if not m:
        raise ConfigError(str(p), None, "SRTM file name must give its south-west corner "
                          "(e.g. N28E112.hgt)")
    try:
        raw = np.fromfile(p, dtype=">i2")
    except OSError as exc:
        raise ConfigError(str(p), None, f"cannot read: {exc.strerror or exc}") from None
    n = math.isqrt(raw.size)
    if n * n != raw.size or n not in (1201, 3601):
        raise ConfigError(str(p), None, f"{raw.size * 2} bytes is not an SRTM tile, expected "
                          "1201 x 1201 or 3601 x 3601 int16 samples")
    lat = int(m.group(2)) * (1 if m.group(1).upper() == "N" else -1)
    lon = int(m.group(4)) * (1 if m.group(3).upper() == "E" else -1)
    heights = raw.reshape(n, n).astype(float)
    heights[raw.reshape(n, n) == HGT_VOID] = np.nan
    step = 1.0 / (n - 1)
    return Dem(str(p), heights, float(lon), float(lat + 1), step, -step)


def _read_geotiff(p: Path) -> Dem:
    try:
        import rasterio
    except ImportError:
        raise ConfigError(str(p), None, "reading a GeoTIFF DEM needs rasterio: "
                          "pip install 'gcs-planner[dem]'") from None
    try:
        with rasterio.open(p) as ds:
            band = ds.read(1, masked=True).astype(float)
            t, crs = ds.transform, ds.crs
    except rasterio.errors.RasterioError as exc:
        raise ConfigError(str(p), None, f"not a readable GeoTIFF ({exc})") from None
    if crs is None:
        raise ConfigError(str(p), None, "the GeoTIFF has no CRS, expected a georeferenced DEM")
    if t.b != 0 or t.d != 0:
        raise ConfigError(str(p), None, "rotated rasters are not supported, expected north-up")
    heights = np.ma.filled(band, np.nan)
    geographic = crs.to_epsg() == 4326
    # transform gives the corner of pixel (0, 0); samples are taken at pixel centres
    return Dem(str(p), heights, t.c + t.a / 2, t.f + t.e / 2, t.a, t.e,
               None if geographic else crs)


class DemTerrain:
    """The ground of a site from a DEM, in the site's ENU frame (what :class:`Terrain` offers).

    ENU z of the ground at (x, y) is the DEM height at the latitude/longitude of (x, y, 0),
    expressed in the frame like a tower base is (``frame.to_enu(lat, lon, h)``). Given the
    scene's rectangle ``lo``..``hi``, the heights are sampled once on a grid at half the
    DEM's resolution (at most :data:`MAX_CELLS` cells) and looked up there: the planner
    asks for single points millions of times, and a geodetic conversion each time made a
    plan six times slower.
    """

    MAX_CELLS = 1_000_000

    def __init__(self, dem: Dem, frame: LocalFrame, lo=None, hi=None) -> None:
        self.dem, self.frame = dem, frame
        self._fine = None
        if lo is not None and hi is not None:
            area = max((hi[0] - lo[0]) * (hi[1] - lo[1]), 1.0)
            spacing = max(1.0, self.pixel_m() / 2.0, math.sqrt(area / self.MAX_CELLS))
            self._lo, self._hi = (float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1]))
            self._fine = self.grid(lo, hi, spacing)

    def pixel_m(self) -> float:
        """The DEM's sample spacing in metres (north-south)."""
        return abs(self.dem.dy) * (111_320.0 if self.dem.crs is None else 1.0)

    def exact_z(self, x, y) -> np.ndarray:
        """Ground z at arrays (x, y) straight from the DEM.

        Raises ConfigError when a point lies outside the DEM or next to a hole in it.
        """
        xs, ys = np.ravel(np.asarray(x, float)), np.ravel(np.asarray(y, float))
        geo = self.frame.points_to_geodetic(np.column_stack([xs, ys, np.zeros_like(xs)]))
        h = self.dem.sample(geo[:, 1], geo[:, 0])
        bad = np.flatnonzero(~np.isfinite(h))
        if bad.size:
            k = int(bad[0])
            raise ConfigError(self.dem.source, None, f"no height at lat {geo[k, 0]:.6f} lon "
                              f"{geo[k, 1]:.6f} ({bad.size} point(s) outside the DEM or "
                              "in a hole), expected a DEM covering the whole site")
        import pymap3d

        o = self.frame.origin
        z = pymap3d.geodetic2enu(geo[:, 0], geo[:, 1], h, o.lat, o.lon, o.alt)[2]
        return np.asarray(z, float).reshape(np.shape(x))

    def ground_z(self, x, y) -> np.ndarray | float:
        """Ground height at (x, y); scalars in, float out; arrays in, array out."""
        scalar = np.ndim(x) == 0 and np.ndim(y) == 0
        fine = self._fine
        if fine is None:
            z = self.exact_z(x, y)
            return float(z) if scalar else z
        if scalar:
            if self._lo[0] <= x <= self._hi[0] and self._lo[1] <= y <= self._hi[1]:
                return fine.z_at(float(x), float(y))
            return float(self.exact_z(x, y))

        xa, ya = np.asarray(x, float), np.asarray(y, float)
        z = grid_z(fine, xa, ya)
        out = (xa < self._lo[0]) | (xa > self._hi[0]) | (ya < self._lo[1]) | (ya > self._hi[1])
        if np.any(out):
            z = np.where(out, self.exact_z(np.where(out, xa, self._lo[0]),
                                           np.where(out, ya, self._lo[1])), z)
        return z

    def grid(self, lo, hi, spacing: float = 10.0):
        """The ground sampled (from the DEM itself) on a regular grid over lo..hi (x, y)."""

        return sample_grid(self.exact_z, lo, hi, spacing)
