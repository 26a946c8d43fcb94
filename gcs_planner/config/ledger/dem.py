"""Ground heights from a DEM raster (GeoTIFF) at given longitudes/latitudes, via rasterio.

Used for ledger rows without a ground altitude. The raster's own CRS is honoured
(points are transformed from WGS-84 with pyproj when it is not geographic WGS-84);
the raster's heights are taken as metres AMSL, as national DEMs (SRTM, Copernicus GLO-30:
EGM96/EGM2008) state them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gcs_planner.errors import ConfigError


def sample_dem(path: str | Path, lonlat: list[tuple[float, float]]) -> list[float | None]:
    """The DEM height at each (lon, lat), ``None`` outside the raster or on nodata."""
    name = str(path)
    try:
        import rasterio
    except ImportError:
        raise ConfigError(name, None, "reading a DEM needs rasterio (pip install 'gcs-planner[dem]')") from None
    try:
        with rasterio.open(name) as ds:
            xs, ys = _to_raster_crs(ds, lonlat)
            out: list[float | None] = []
            band = ds.read(1, masked=True)
            for x, y in zip(xs, ys):
                row, col = ds.index(x, y)
                inside = 0 <= row < ds.height and 0 <= col < ds.width
                value = band[row, col] if inside else np.ma.masked
                out.append(None if value is np.ma.masked or not np.isfinite(value) else float(value))
            return out
    except rasterio.errors.RasterioError as exc:
        raise ConfigError(name, None, f"not a readable DEM raster ({exc}), expected a GeoTIFF") from None


def _to_raster_crs(ds, lonlat: list[tuple[float, float]]) -> tuple[list[float], list[float]]:
    lon = [p[0] for p in lonlat]
    lat = [p[1] for p in lonlat]
    if ds.crs is None or ds.crs.to_epsg() == 4326:
        return lon, lat
    from pyproj import Transformer

    t = Transformer.from_crs("EPSG:4326", ds.crs.to_wkt(), always_xy=True)
    x, y = t.transform(lon, lat)
    return list(np.atleast_1d(x)), list(np.atleast_1d(y))


__all__ = ["sample_dem"]
