"""People-conserving resampling of the population raster onto the map grid."""

from __future__ import annotations

import math

import numpy as np
import pyproj
from affine import Affine

from riskroute.engine.map_grid import MapGrid
from riskroute.errors import InputError
from riskroute.population import PopulationRaster


# ------------------------------------------------------------------------------ population
def resample_population(
    population: PopulationRaster,
    grid: MapGrid,
    pad: int,
    block: tuple[int, int, int, int] | None = None,
    covered_out: list[np.ndarray] | None = None,
) -> tuple[np.ndarray, float]:
    """People-conserving resampling of the population onto the map grid, padded by ``pad`` cells.

    ``block=(row0, col0, rows, cols)`` (cells of ``grid``) resamples only that block and its
    ``pad`` halo, on the same cell alignment and with the same cell areas as the whole grid:
    the result equals the corresponding block of the whole padded grid (a map tile, §18), and
    its coverage is that of the block's halo.

    People per native cell (density × true cell area) are summed into the map cells by area
    overlap (GDAL's ``sum`` resampling) and divided by the map cells' true area. A map cell that
    touches nodata is NaN (under the raster's nodata policy ``"error"``).

    Returns
    -------
    density : ndarray, shape (height + 2 pad, width + 2 pad)
        People/m² on the padded grid; NaN on nodata.
    coverage : float
        Share of the padded grid covered by the raster [-]; < 1 means part of the footprint
        around the area is off the raster.

    Raises
    ------
    InputError
        The area does not overlap the raster.
    """
    from rasterio.warp import transform_bounds
    from rasterio.windows import from_bounds

    t = grid.transform
    r = grid.resolution_m
    b_row, b_col, b_rows, b_cols = (0, 0, grid.height, grid.width) if block is None else block
    shape = (b_rows + 2 * pad, b_cols + 2 * pad)
    native = pyproj.CRS.from_user_input(population.crs)
    # one resampling factor (destination cells per native cell) for the whole padded grid, as
    # GDAL's XSCALE/YSCALE warp options: GDAL would otherwise derive it per processing chunk,
    # so it would vary with the extent of a request (§18)
    whole = (grid.height + 2 * pad, grid.width + 2 * pad)
    gx0, gy1 = t.c - pad * r, t.f + pad * r
    g_left, g_bottom, g_right, g_top = transform_bounds(
        grid.crs, native, gx0, gy1 - whole[0] * r, gx0 + whole[1] * r, gy1, densify_pts=21
    )
    g_window = from_bounds(g_left, g_bottom, g_right, g_top, transform=population.transform)
    scale = {
        "XSCALE": repr(whole[1] / abs(float(g_window.width))),
        "YSCALE": repr(whole[0] / abs(float(g_window.height))),
    }
    summed = np.full(shape, np.nan)
    covered = np.zeros(shape, dtype=np.float32)
    touches_nodata = np.zeros(shape, dtype=np.float32)
    # GDAL's sum weights depend (~1e-10) on the extent of the request, so the padded grid is
    # warped in blocks of a fixed lattice anchored at its corner; a tile warps the same blocks
    # and takes its window out of them: its people equal the whole grid's bit for bit (§18)
    lattice = RESAMPLE_BLOCK_CELLS
    p_row, p_col = b_row, b_col  # the window's corner on the padded grid
    for lr in range(p_row // lattice * lattice, p_row + shape[0], lattice):
        for lc in range(p_col // lattice * lattice, p_col + shape[1], lattice):
            block_shape = (min(lattice, whole[0] - lr), min(lattice, whole[1] - lc))
            block_transform = Affine(r, 0.0, gx0 + lc * r, 0.0, -r, gy1 - lr * r)
            warped = _warp_block(population, grid.crs, block_transform, block_shape, scale)
            r0, r1 = max(lr, p_row), min(lr + block_shape[0], p_row + shape[0])
            c0, c1 = max(lc, p_col), min(lc + block_shape[1], p_col + shape[1])
            if warped is None or r1 <= r0 or c1 <= c0:
                continue
            source = (slice(r0 - lr, r1 - lr), slice(c0 - lc, c1 - lc))
            target = (slice(r0 - p_row, r1 - p_row), slice(c0 - p_col, c1 - p_col))
            for into, part in zip((summed, covered, touches_nodata), warped, strict=True):
                into[target] = part[source]
    padded_grid = MapGrid(
        grid.crs,
        Affine(r, 0.0, t.c - pad * r, 0.0, -r, t.f + pad * r),
        whole[1],
        whole[0],
        r,
        np.ones((0, 0), bool),
        grid.frame,
    )
    area = padded_grid.cell_area_m2(None if block is None else (b_row, b_col, *shape))
    out = np.nan_to_num(summed, nan=0.0) / area
    out[(touches_nodata > 0) | (covered < 0.999)] = np.nan
    if covered_out is not None:
        covered_out.append(covered >= 0.999)
    coverage = float(np.mean(covered >= 0.999))
    if coverage == 0.0 and block is None:
        raise InputError(
            "the map area does not overlap the population raster; choose an area on it",
            file=population.path,
        )
    return out, coverage


#: side of the lattice blocks the population is warped in [cells] (see resample_population)
RESAMPLE_BLOCK_CELLS = 256


def _warp_block(
    population: PopulationRaster,
    crs: pyproj.CRS,
    dst_transform: Affine,
    shape: tuple[int, int],
    scale: dict[str, str],
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """People summed into one lattice block, its raster coverage and its nodata touch
    (None when the block does not overlap the raster)."""
    from rasterio.warp import Resampling, reproject, transform_bounds
    from rasterio.windows import Window, from_bounds

    from riskroute.raster_profile import ignore_spurious_georeferencing_warning

    ignore_spurious_georeferencing_warning()

    r = dst_transform.a
    x0, y1 = dst_transform.c, dst_transform.f
    x1, y0 = x0 + shape[1] * r, y1 - shape[0] * r
    native = pyproj.CRS.from_user_input(population.crs)
    left, bottom, right, top = transform_bounds(crs, native, x0, y0, x1, y1, densify_pts=21)
    grid = MapGrid(crs, dst_transform, shape[1], shape[0], r, np.ones((0, 0), bool), np.eye(2))
    window = from_bounds(left, bottom, right, top, transform=population.transform)
    col0 = max(math.floor(window.col_off) - 1, 0)
    row0 = max(math.floor(window.row_off) - 1, 0)
    col1 = min(math.ceil(window.col_off + window.width) + 1, population.width)
    row1 = min(math.ceil(window.row_off + window.height) + 1, population.height)
    if col1 <= col0 or row1 <= row0:
        return None
    win = Window(col0, row0, col1 - col0, row1 - row0)
    density = population.read_density(win)
    people = density * population.cell_area_aligned(win)  # window-independent (§18)
    nodata = np.isnan(people)
    src = np.where(nodata, np.nan, people).astype(np.float64)
    src_transform = population.transform @ Affine.translation(col0, row0)
    summed = np.full(shape, np.nan)
    reproject(
        src,
        summed,
        src_transform=src_transform,
        src_crs=population.crs.to_wkt(),
        src_nodata=np.nan,
        dst_transform=dst_transform,
        dst_crs=grid.crs.to_wkt(),
        **scale,
        dst_nodata=np.nan,
        resampling=Resampling.sum,
    )
    # where the raster is: 1, elsewhere 0 (off the raster → NaN, as nodata)
    covered = np.zeros(shape, dtype=np.float32)
    reproject(
        np.ones(src.shape, dtype=np.float32),
        covered,
        src_transform=src_transform,
        src_crs=population.crs.to_wkt(),
        dst_transform=dst_transform,
        dst_crs=grid.crs.to_wkt(),
        **scale,
        dst_nodata=0.0,
        resampling=Resampling.average,
    )
    touches_nodata = np.zeros(shape, dtype=np.float32)
    if nodata.any():
        reproject(
            nodata.astype(np.float32),
            touches_nodata,
            src_transform=src_transform,
            src_crs=population.crs.to_wkt(),
            dst_transform=dst_transform,
            dst_crs=grid.crs.to_wkt(),
            **scale,
            resampling=Resampling.max,
        )
    return summed, covered, touches_nodata
