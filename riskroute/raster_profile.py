"""How riskroute drives rasterio, in one place: the creation options of every GeoTIFF it writes
(float data, lossless) and the one warning filter of its array reprojections."""

from __future__ import annotations

from typing import Any

#: a raster at least this many cells wide and high is written in square tiles of this size
TILE = 256


def geotiff_profile(
    width: int, height: int, count: int, dtype: str, crs: Any, transform: Any, **options: Any
) -> dict[str, Any]:
    """rasterio's profile of a float GeoTIFF: DEFLATE with the floating-point predictor, tiled
    (:data:`TILE` cells) when the raster is at least a tile each way, striped otherwise.

    Parameters
    ----------
    width, height : int
        Columns and rows.
    count : int
        Bands.
    dtype : str
        ``"float32"`` or ``"float64"``.
    crs, transform
        The grid (a CRS or its WKT, an affine transform).
    **options
        More creation options (``nodata``, ``zlevel``, ``BIGTIFF``, …).
    """
    profile: dict[str, Any] = {
        "driver": "GTiff",
        "width": width,
        "height": height,
        "count": count,
        "dtype": dtype,
        "crs": crs,
        "transform": transform,
        "compress": "deflate",
        "predictor": 3,
        **options,
    }
    if width >= TILE and height >= TILE:
        profile.update(tiled=True, blockxsize=TILE, blockysize=TILE)
    return profile


def ignore_spurious_georeferencing_warning() -> None:
    """Silence, process-wide, rasterio's spurious ``NotGeoreferencedWarning`` of an in-memory
    reproject ("Dataset has no geotransform, gcps, or rpcs"), before each array reprojection.

    ``rasterio.warp.reproject`` of a NumPy array builds in-memory datasets and sometimes warns
    before it has set their transform, mostly in threads (Dask's workers, a fleet's routes;
    opendatacube/odc-geo#131); the transforms riskroute passes are always set. The filter is
    process-wide because ``warnings.catch_warnings`` is not thread-safe: restored by one thread
    while another warns, it lets the warning through. ``filterwarnings`` replaces an equal
    filter, so calling this often adds one entry.
    """
    import warnings

    from rasterio.errors import NotGeoreferencedWarning

    warnings.filterwarnings(
        "ignore", message="Dataset has no geotransform", category=NotGeoreferencedWarning
    )
