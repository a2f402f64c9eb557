"""Risk maps in tiles (docs/model.md §18): each tile a Dask task that reads its own window of
the population raster (its block plus a halo of the kernel radius), correlates it with the
shared kernel and writes its block as one GeoTIFF; the parent keeps only the tiles' paths and
their :class:`~riskroute.engine.maps.MapStatistics`, never a full-area array of values.

The halo holds every cell a footprint reaches, the population is warped on a lattice anchored
at the padded grid's corner and the cell areas come from the same coarse nodes as the whole
grid, so every tile equals its block of the untiled map bit for bit (tests/unit/engine/
test_map_tiles.py). Memory per task is bounded by the tile, not the area.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyproj
from affine import Affine

from riskroute.engine.map_correlate import DIRECT_MAX_NONZERO, correlate
from riskroute.engine.map_grid import MapGrid, band_descriptions, mean_and_worst
from riskroute.engine.map_kernel import MapKernel
from riskroute.engine.map_population import resample_population
from riskroute.engine.map_results import MapProblem, MapResult, MapStatistics
from riskroute.engine.tile_files import (
    MapTile,
    Window,
    grid_description,
    tile_name,
    tile_windows,
    write_tile_geotiff,
)
from riskroute.errors import InputError, ParameterError
from riskroute.population import PopulationRaster

__all__ = [
    "MapTile",
    "TiledRiskMap",
    "grid_description",
    "map_tile",
    "tile_name",
    "tile_windows",
    "tiled_map",
]


def map_tile(
    population_source: tuple[str, str, str, int],
    grid_source: tuple[str, tuple[float, ...], int, int, float, list[list[float]]],
    pad: int,
    window: Window,
    kernels: np.ndarray,
    method: str,
    inside: np.ndarray,
    target: float,
    path: str,
) -> dict[str, Any]:
    """One tile of a tiled map (a Dask task; module level, picklable arguments only).

    Opens the population raster itself (by path, so every worker must see the file), resamples
    the tile's block plus its ``pad`` halo (:func:`resample_population` with ``window``),
    correlates it with every heading's kernel, writes the block's GeoTIFF to ``path``
    (:func:`write_tile_geotiff`) and reduces it to its statistics.

    Parameters
    ----------
    population_source : (path, units, nodata policy, band)
    grid_source : (CRS WKT, affine transform coefficients, width, height, resolution [m], frame)
        The whole map grid (its description only: no full-area array).
    pad : int
        Halo [cells] = kernel radius.
    window : (row0, col0, rows, cols)
        The tile [cells of the whole grid].
    kernels : ndarray, shape (H, 2 pad + 1, 2 pad + 1)
        The shared kernel K_θ (eq. 10.2).
    method : {"direct", "fft"}
    inside : ndarray of bool, shape (rows, cols)
        The tile's cells in the area.
    target : float
        Target level of safety [1/h] (for the statistics).
    path : str
        Where the tile's GeoTIFF goes.

    Returns
    -------
    dict
        ``window``; ``statistics`` (:class:`MapStatistics` of the block); ``covered`` and
        ``cells``: covered cells and cells of the part of the padded grid this tile owns (its
        block, plus the outer halo for the tiles on the grid's edge) [count];
        ``density_shape`` (the largest array the task allocated per band, rows + 2 pad by
        cols + 2 pad); ``peak_rss_mb`` (of the worker process so far [MB]).
    """
    import resource

    pop_path, units, nodata, band = population_source
    wkt, coefficients, width, height, resolution, frame = grid_source
    grid = MapGrid(
        pyproj.CRS.from_wkt(wkt),
        Affine(*coefficients[:6]),
        int(width),
        int(height),
        float(resolution),
        np.ones((0, 0), bool),
        np.asarray(frame, float),
    )
    row0, col0, rows, cols = window
    covered: list[np.ndarray] = []
    with PopulationRaster.open(pop_path, units=units, nodata=nodata, band=band) as population:
        density, _ = resample_population(population, grid, pad, window, covered)
    values = np.empty((kernels.shape[0], rows, cols), dtype=np.float32)
    for k in range(kernels.shape[0]):
        values[k] = correlate(density, kernels[k], method)  # type: ignore[arg-type]
    values[:, ~inside] = np.nan
    mean_worst = mean_and_worst(values)
    statistics = MapStatistics.of_block(
        values, inside, grid.cell_area_m2(window), target, (row0, col0), mean_worst=mean_worst
    )
    t = grid.transform
    write_tile_geotiff(
        Path(path),
        values,
        mean_worst,
        wkt,
        Affine(t.a, 0.0, t.c + col0 * t.a, 0.0, t.e, t.f + row0 * t.e),
        band_descriptions(np.arange(kernels.shape[0]) * (360.0 / kernels.shape[0])),
    )
    top = 0 if row0 == 0 else pad
    bottom = rows + 2 * pad if row0 + rows == height else rows + pad
    left = 0 if col0 == 0 else pad
    right = cols + 2 * pad if col0 + cols == width else cols + pad
    owned = covered[0][top:bottom, left:right]
    return {
        "window": window,
        "statistics": statistics,
        "covered": int(owned.sum()),
        "cells": int(owned.size),
        "density_shape": density.shape,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


@dataclass(frozen=True, kw_only=True)
class TiledRiskMap(MapResult):
    """A finished risk map in tiles on disk: one GeoTIFF per tile (:func:`write_tile_geotiff`).

    Attributes
    ----------
    tiles : tuple of MapTile
        Row-major; together they cover the grid once.
    tile_cells : int
        Tile side [cells].
    """

    tiles: tuple[MapTile, ...]
    tile_cells: int

    def read(
        self, bands: Sequence[int] | None = None, rows: tuple[int, int] | None = None
    ) -> np.ndarray:
        """Bands (1-based: 1 mean, 2 worst, 3 + k heading bin k) of rows ``rows`` (default
        all) of the mosaic [1/h], float32, shape (bands, rows, width)."""
        import rasterio
        from rasterio.windows import Window as RioWindow

        bands = list(bands) if bands is not None else list(range(1, 3 + self.headings))
        row0, row1 = rows if rows is not None else (0, self.grid.height)
        out = np.full((len(bands), row1 - row0, self.grid.width), np.nan, dtype=np.float32)
        for tile in self.tiles:
            r0, c0, nr, nc = tile.window
            a, b = max(r0, row0), min(r0 + nr, row1)
            if b <= a:
                continue
            with rasterio.open(tile.path) as src:
                out[:, a - row0 : b - row0, c0 : c0 + nc] = src.read(
                    bands, window=RioWindow(0, a - r0, nc, b - a)
                )
        return out

    def mean_worst_rows(self, row0: int, row1: int) -> tuple[np.ndarray, np.ndarray]:
        both = self.read([1, 2], (row0, row1))
        return both[0], both[1]

    def tiles_in(self, folder: Path) -> tuple[MapTile, ...]:
        """The tiles, in ``folder``: where they are when they were written there, else copied."""
        import shutil

        folder.mkdir(parents=True, exist_ok=True)
        placed = []
        for tile in self.tiles:
            target = folder / tile.path.name
            if tile.path.resolve() != target.resolve():
                shutil.copyfile(tile.path, target)
            placed.append(MapTile(tile.window, target))
        return tuple(placed)


def tiled_map(
    problem: MapProblem,
    grid: MapGrid,
    excluded: np.ndarray,
    kernel: MapKernel,
    modes: list[str],
    lap: Callable[[str], None],
    timings: dict[str, float],
    *,
    tile_cells: int,
    tile_dir: Path,
    scheduler: str | None,
    workers: int | None,
    progress: Callable[[int, int], None] | None,
) -> TiledRiskMap:
    """The tiled path of :func:`riskroute.engine.maps.compute_risk_map` (docs/model.md §18).

    Raises
    ------
    ParameterError
        ``tile_cells`` not ≥ 1; ``tile_dir`` cannot be created.
    InputError
        The area does not overlap the population raster.
    """
    from riskroute.scale import run_tasks

    windows = tile_windows(grid.height, grid.width, tile_cells)
    try:
        tile_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(
            f"cannot create the folder {tile_dir}: {exc.strerror or exc}", "tile_dir"
        ) from None
    method = problem.method
    if method == "auto":
        method = "direct" if kernel.nonzero <= DIRECT_MAX_NONZERO else "fft"
    pop = problem.population
    population_source = (str(pop.path), pop.units, pop.nodata_policy, int(pop.band))
    grid_source = grid_description(grid)
    pad = kernel.radius
    target = problem.target_fatalities_per_flight_hour
    tiles = tuple(MapTile(w, tile_dir / tile_name(w)) for w in windows)
    results = run_tasks(
        map_tile,
        [
            (
                population_source,
                grid_source,
                pad,
                tile.window,
                kernel.values,
                method,
                np.ascontiguousarray(
                    grid.inside[
                        tile.window[0] : tile.window[0] + tile.window[2],
                        tile.window[1] : tile.window[1] + tile.window[3],
                    ]
                ),
                target,
                str(tile.path),
            )
            for tile in tiles
        ],
        scheduler=scheduler,
        workers=workers,
        progress=progress,
    )
    covered = sum(result["covered"] for result in results)
    cells = sum(result["cells"] for result in results)
    coverage = covered / cells
    if coverage == 0.0:
        raise InputError(
            "the map area does not overlap the population raster; choose an area on it",
            file=pop.path,
        )
    statistics = MapStatistics.combine([result["statistics"] for result in results])
    lap("correlation")
    # the density around the map's maximum (for its Monte Carlo error), as the whole map has it
    row = col = 0
    if statistics.maximum is not None:
        row, col = statistics.maximum[1], statistics.maximum[2]
    density, _ = resample_population(pop, grid, pad, (row, col, 1, 1))
    return TiledRiskMap(
        grid=grid,
        kernel=kernel,
        excluded=excluded,
        target_fatalities_per_flight_hour=target,
        statistics=statistics,
        density=density,
        pad=pad,
        modes=modes,
        extras={
            "method": method,
            "coverage": coverage,
            "timings_s": timings,
            "tiles": len(windows),
            "tile_cells": int(tile_cells),
            "worker_peak_rss_mb": max(result["peak_rss_mb"] for result in results),
        },
        density_origin=(row, col),
        tiles=tiles,
        tile_cells=int(tile_cells),
    )
