"""A map's tiles on disk: tile windows and names, one tile's GeoTIFF, the grid's description."""

from __future__ import annotations

import os
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from affine import Affine

from riskroute.engine.map_grid import MapGrid
from riskroute.errors import ParameterError
from riskroute.raster_profile import geotiff_profile

Window = tuple[int, int, int, int]


def tile_windows(height: int, width: int, tile_cells: int) -> list[Window]:
    """The tiles of a height × width grid: ``(row0, col0, rows, cols)``, row-major [cells].

    Raises
    ------
    ParameterError
        ``tile_cells`` not a whole number ≥ 1.
    """
    if isinstance(tile_cells, bool) or not isinstance(tile_cells, int | np.integer):
        raise ParameterError(f"must be a whole number of cells (got {tile_cells!r})", "tile_cells")
    if tile_cells < 1:
        raise ParameterError(f"must be ≥ 1 cell (got {tile_cells})", "tile_cells")
    n = int(tile_cells)
    return [
        (r, c, min(n, height - r), min(n, width - c))
        for r in range(0, height, n)
        for c in range(0, width, n)
    ]


def tile_name(window: Window) -> str:
    """File name of a tile: ``r<row0>_c<col0>.tif`` (zero-padded to 6 digits)."""
    return f"r{window[0]:06d}_c{window[1]:06d}.tif"


@dataclass(frozen=True)
class MapTile:
    """One written tile: its block of the grid [cells] and its GeoTIFF."""

    window: Window
    path: Path


def write_tile_geotiff(
    path: Path,
    values: np.ndarray,
    mean_worst: tuple[np.ndarray, np.ndarray],
    crs_wkt: str,
    transform: Affine,
    descriptions: Sequence[str],
) -> None:
    """One tile's GeoTIFF, atomically (a temporary name, then a rename in the same folder).

    Band 1 the mean over headings, band 2 the worst (``mean_worst``: :func:`mean_and_worst` of
    ``values``), band 3 + k heading bin k; float32, deflate (predictor 3), tiled 256 × 256 when
    the tile is that large, nodata NaN.
    """
    import rasterio

    mean, worst = mean_worst
    heads, rows, cols = values.shape
    profile = geotiff_profile(
        cols,
        rows,
        2 + heads,
        "float32",
        crs_wkt,
        transform,
        nodata=float("nan"),
        zlevel=1,
        BIGTIFF="IF_SAFER",
    )
    # a task rerun after a lost worker may write the same tile: its own temporary name
    part = path.with_name(f"{path.name}.part-{os.getpid()}-{threading.get_ident()}")
    try:
        with rasterio.open(part, "w", **profile) as dst:
            dst.write(mean.astype(np.float32), 1)
            dst.write(worst.astype(np.float32), 2)
            dst.write(values, indexes=list(range(3, 3 + heads)))
            for band, text in enumerate(descriptions, start=1):
                dst.set_band_description(band, text)
        os.replace(part, path)
    finally:
        part.unlink(missing_ok=True)


def grid_description(
    grid: MapGrid,
) -> tuple[str, tuple[float, ...], int, int, float, list[list[float]]]:
    """A map grid as :func:`map_tile` takes it (picklable, no full-area array): CRS WKT, affine
    coefficients, width, height [cells], resolution [m] and the local frame."""
    t = grid.transform
    return (
        grid.crs.to_wkt(),
        (t.a, t.b, t.c, t.d, t.e, t.f),
        grid.width,
        grid.height,
        grid.resolution_m,
        grid.frame.tolist(),
    )
