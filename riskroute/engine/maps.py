"""Risk maps over an area: the harm-weighted impact kernel per heading, correlated with people.

For a flight at cell centre c with heading θ (docs/model.md §10), ``run`` would compute

    M_θ(c) = Σ_m λ_m · E[ ρ(c + p_θ) · A_c · P_F ]          (eq. 10.1; paper eq. 33, §4)

over the failure modes m (rate λ_m) and the joint draws of descent and wind, with
p_θ = R(θ)·[x, y]ᵀ + f_w·w·t_im. On a grid of cell size r this is a correlation

    M_θ(c) = Σ_Δ K_θ(Δ) · ρ(c + Δ),   K_θ(Δ) = Σ_m λ_m E[A_c·P_F · 1(p_θ in cell Δ)]   (eq. 10.2)

with ρ the population density resampled people-conservingly onto the map grid. The kernel comes
from the same common random numbers and descent/harm tables as ``run``
(:func:`~riskroute.engine.draws.draw_common_numbers`,
:func:`~riskroute.engine.tables.build_compact_tables`), so the map, a planned route and its final
assessment agree up to the resolution error (sample at the cell centre, impact snapped to a
cell, density averaged over a map cell) and the Monte Carlo error.

The correlation runs as direct sums (compiled, exact, NaN-propagating) when the kernel has few
non-zero cells and by FFT otherwise (docs/benchmarks.md, "Risk maps", measures the crossover).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pyproj
from affine import Affine
from numba import njit, prange

from riskroute.engine.draws import Draws, draw_common_numbers
from riskroute.engine.tables import DescentSetup, build_compact_tables, check_tables
from riskroute.errors import InputError, ParameterError
from riskroute.harm import HarmModel
from riskroute.population import PopulationRaster
from riskroute.route.areas import Area

__all__ = [
    "DIRECT_MAX_NONZERO",
    "MapGrid",
    "MapKernel",
    "MapProblem",
    "MapResult",
    "MapStatistics",
    "ModeImpacts",
    "RiskMap",
    "ballistic_impacts",
    "band_descriptions",
    "compute_risk_map",
    "correlate",
    "heading_centres_deg",
    "map_grid",
    "map_kernel",
    "mean_and_worst",
    "resample_population",
]

#: the direct sums are used up to this many non-zero kernel cells per heading, FFT above
#: (measured crossover on the 2-core benchmark machine, docs/benchmarks.md "Risk maps")
DIRECT_MAX_NONZERO = 400
_FASTMATH = {"reassoc", "contract"}


# ------------------------------------------------------------------------------ the grid
@dataclass(frozen=True)
class MapGrid:
    """A north-up grid in a metric CRS (the UTM zone of the area).

    Attributes
    ----------
    crs : pyproj.CRS
    transform : affine.Affine
        Pixel → CRS coordinates (north-up, square cells).
    width, height : int
        Cells.
    resolution_m : float
        Cell size in grid metres [m].
    inside : ndarray of bool, shape (height, width)
        Cells whose centre lies in the area.
    frame : ndarray, shape (2, 2)
        d[x, y]/d[east, north] at the area's centre [grid m / m]: the UTM scale factor and the
        meridian convergence (eq. 10.3).
    """

    crs: pyproj.CRS
    transform: Affine
    width: int
    height: int
    resolution_m: float
    inside: np.ndarray
    frame: np.ndarray

    @property
    def cells(self) -> int:
        return self.width * self.height

    def centres_xy(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """CRS coordinates of cell centres [m]."""
        t = self.transform
        return t.c + (cols + 0.5) * t.a, t.f + (rows + 0.5) * t.e

    def lonlat(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """WGS84 lon, lat of cell centres [deg]."""
        x, y = self.centres_xy(np.asarray(rows, float), np.asarray(cols, float))
        to_ll = pyproj.Transformer.from_crs(self.crs, "EPSG:4326", always_xy=True)
        lon, lat = to_ll.transform(x, y)
        return np.asarray(lon), np.asarray(lat)

    def cell_of(self, lon: np.ndarray, lat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of the cells holding WGS84 points (may be outside the grid)."""
        to_xy = pyproj.Transformer.from_crs("EPSG:4326", self.crs, always_xy=True)
        x, y = to_xy.transform(np.asarray(lon, float), np.asarray(lat, float))
        t = self.transform
        cols = np.floor((np.asarray(x) - t.c) / t.a).astype(np.int64)
        rows = np.floor((np.asarray(y) - t.f) / t.e).astype(np.int64)
        return rows, cols

    def cell_area_m2(self, window: tuple[int, int, int, int] | None = None) -> np.ndarray:
        """True (ellipsoidal) area of each cell [m²], shape (height, width): r² / k² with the
        point scale factor k (exact on a coarse grid, bilinear in between; ~1e-9 relative).

        ``window=(row0, col0, rows, cols)`` gives the areas of that block only, interpolated
        between the same coarse nodes as the whole grid (so a tile's areas equal the whole
        grid's cells bit for bit), shape (rows, cols).
        """
        from scipy.interpolate import RegularGridInterpolator

        step = 64
        rows = np.unique(np.append(np.arange(0, self.height, step), self.height - 1))
        cols = np.unique(np.append(np.arange(0, self.width, step), self.width - 1))
        rr, cc = np.meshgrid(rows, cols, indexing="ij")
        lon, lat = self.lonlat(rr.ravel(), cc.ravel())
        factors = pyproj.Proj(self.crs).get_factors(lon, lat)
        areal = np.asarray(factors.areal_scale).reshape(rr.shape)
        coarse = self.resolution_m**2 / areal
        r0, c0, nr, nc = (0, 0, self.height, self.width) if window is None else window
        if rows.size == 1 or cols.size == 1:
            return np.full((nr, nc), float(coarse.mean()))
        interp = RegularGridInterpolator((rows, cols), coarse)
        gr, gc = np.meshgrid(np.arange(r0, r0 + nr), np.arange(c0, c0 + nc), indexing="ij")
        return interp(np.column_stack([gr.ravel(), gc.ravel()])).reshape(gr.shape)


def _utm_for(lon: float, lat: float) -> pyproj.CRS:
    from riskroute.route import utm_crs_for

    return utm_crs_for(lon, lat)


def map_grid(
    area: Area,
    resolution_m: float,
    max_cells: int,
    exclude: Area | None = None,
    *,
    tiles_hint: int | None = None,
) -> tuple[MapGrid, np.ndarray]:
    """The map grid of an area and its excluded cells.

    The grid is north-up in the UTM zone of the area's centre, its edges on multiples of
    ``resolution_m``, covering the area's bounding box.

    Parameters
    ----------
    area : Area
    resolution_m : float
        Cell size [m], > 0.
    max_cells : int
        Refuse grids with more cells.
    exclude : Area, optional
        Areas a planned route may not enter.
    tiles_hint : int, optional
        The limit in tiles [cells], named in the error when larger than ``max_cells``.

    Returns
    -------
    grid : MapGrid
    excluded : ndarray of bool, shape (height, width)
        Cells touched by ``exclude`` (all-touched rasterisation).

    Raises
    ------
    ParameterError
        ``resolution_m`` not > 0 or giving more than ``max_cells`` cells.
    """
    from rasterio.features import rasterize

    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise ParameterError(f"must be > 0 m (got {resolution_m})", "resolution_m")
    west, south, east, north = area.bounds()
    crs = _utm_for(0.5 * (west + east), 0.5 * (south + north))
    to_xy = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    xs, ys = [], []
    for polygon in area.polygons:
        x, y = to_xy.transform(polygon[0][:, 0], polygon[0][:, 1])
        xs.append(np.asarray(x))
        ys.append(np.asarray(y))
    x_all, y_all = np.concatenate(xs), np.concatenate(ys)
    r = float(resolution_m)
    x0 = math.floor(x_all.min() / r) * r
    x1 = math.ceil(x_all.max() / r) * r
    y0 = math.floor(y_all.min() / r) * r
    y1 = math.ceil(y_all.max() / r) * r
    width, height = max(round((x1 - x0) / r), 1), max(round((y1 - y0) / r), 1)
    if width * height > max_cells:
        raise ParameterError(
            f"gives {width:,} × {height:,} = {width * height:,} cells over the area, more than "
            f"the limit of {max_cells:,}; use a coarser resolution (at least "
            f"{r * math.sqrt(width * height / max_cells):.3g} m) or a smaller area"
            + (
                f", or compute it in tiles (up to {tiles_hint:,} cells)"
                if tiles_hint is not None and width * height <= tiles_hint
                else ""
            ),
            "resolution_m",
        )
    transform = Affine(r, 0.0, x0, 0.0, -r, y1)

    def shapes(geometries: list[dict[str, Any]]) -> list[dict[str, Any]]:
        out = []
        for g in geometries:
            rings = []
            for ring in g["coordinates"]:
                ring = np.asarray(ring)
                rx, ry = to_xy.transform(ring[:, 0], ring[:, 1])
                rings.append(np.column_stack([rx, ry]).tolist())
            out.append({"type": "Polygon", "coordinates": rings})
        return out

    def mask(geometries: list[dict[str, Any]], all_touched: bool) -> np.ndarray:
        if not geometries:
            return np.zeros((height, width), dtype=bool)
        return rasterize(
            [(g, 1) for g in shapes(geometries)],
            out_shape=(height, width),
            transform=transform,
            fill=0,
            dtype="uint8",
            all_touched=all_touched,
        ).astype(bool)

    inside = mask(area.geometries(), False) & ~mask(area.excluded_geometries(), False)
    if not inside.any():  # an area thinner than a cell: take the cells it touches
        inside = mask(area.geometries(), True)
    excluded = mask(exclude.geometries(), True) if exclude is not None else np.zeros_like(inside)
    if exclude is not None and exclude.holes_out:
        excluded |= mask(exclude.excluded_geometries(), True)
    # local frame at the centre: d[x, y]/d[east, north] from geodesic steps of 1 m
    from riskroute.route import GEOD

    lon_c, lat_c = 0.5 * (west + east), 0.5 * (south + north)
    lons, lats, _ = GEOD.fwd([lon_c] * 4, [lat_c] * 4, [90.0, 270.0, 0.0, 180.0], [50.0] * 4)
    px, py = to_xy.transform(np.asarray(lons), np.asarray(lats))
    frame = np.array(
        [
            [(px[0] - px[1]) / 100.0, (px[2] - px[3]) / 100.0],
            [(py[0] - py[1]) / 100.0, (py[2] - py[3]) / 100.0],
        ]
    )
    return MapGrid(crs, transform, width, height, r, inside, frame), excluded


def mean_and_worst(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over the heading bins and the worst bin of each cell [1/h], values (H, ...) → (...);
    NaN where a heading is NaN (no warnings for all-NaN cells)."""
    with np.errstate(all="ignore"):
        return np.mean(values, axis=0), np.max(values, axis=0)


def band_descriptions(headings_deg: np.ndarray) -> list[str]:
    """Descriptions of a map's bands: mean, worst, then one per heading bin (eq. 10.1)."""
    step = 360.0 / headings_deg.size
    return [
        "fatalities per flight hour, mean over headings",
        "fatalities per flight hour, worst heading",
    ] + [
        f"fatalities per flight hour, heading {h:g} deg (bin {h - step / 2:g} to {h + step / 2:g})"
        for h in headings_deg
    ]


def heading_centres_deg(headings: int) -> np.ndarray:
    """Centre of heading bin k: k·360°/N clockwise from north [deg], k = 0 … N−1."""
    return np.arange(headings) * (360.0 / headings)


# ------------------------------------------------------------------------------ the kernel
@dataclass(frozen=True)
class ModeImpacts:
    """One failure mode's draws at the map's speed and altitude, in the course frame.

    Attributes
    ----------
    name : str
    rate_per_flight_hour : float
        λ_m [1/h].
    along_m, cross_m : ndarray, shape (N,)
        Impact offset along the course and to its right, in still air [m].
    fall_time_s : ndarray, shape (N,)
        Time from the event to the impact [s] (the wind drifts the aircraft this long).
    harm_m2 : ndarray, shape (N,)
        A_c·P_F of each draw [m²].
    """

    name: str
    rate_per_flight_hour: float
    along_m: np.ndarray
    cross_m: np.ndarray
    fall_time_s: np.ndarray
    harm_m2: np.ndarray


def ballistic_impacts(
    descent: DescentSetup,
    harm: HarmModel,
    draws: Draws,
    speed_mps: float,
    altitude_m: float,
    rate_per_flight_hour: float,
) -> ModeImpacts:
    """The ballistic mode's draws from the engine's tables (one speed and altitude node).

    The same tables as ``run`` for a sample at this speed and altitude (a node, no
    interpolation), so the map's kernel and ``run`` use identical impact draws.
    """
    tables = build_compact_tables(
        descent,
        harm,
        draws,
        np.array([float(speed_mps)]),
        np.array([float(altitude_m)]),
        np.zeros(1, dtype=np.int64),
        np.zeros(1, dtype=np.int64),
    )
    check_tables(tables, descent)
    return ModeImpacts(
        "ballistic",
        float(rate_per_flight_hour),
        tables.distance[0].astype(np.float64),
        np.zeros(draws.n),
        tables.fall_time[0].astype(np.float64),
        tables.harm[0].astype(np.float64),
    )


@dataclass(frozen=True)
class MapKernel:
    """K_θ(Δ) of eq. 10.2 for every heading bin, rates included [m²/h].

    Attributes
    ----------
    values : ndarray, shape (H, 2R+1, 2R+1)
        ``values[k, R + dr, R + dc]``: Σ_m λ_m E[A_c P_F · 1(impact dr rows, dc columns from the
        cell)] for heading bin k (rows grow southwards).
    radius : int
        R [cells].
    headings_deg : ndarray, shape (H,)
    draws : int
    total : float
        Σ_Δ K = Σ_m λ_m E[A_c P_F] [m²/h] (the same for every heading).
    total_rse : float
        Monte Carlo relative standard error of ``total`` [-].
    mean_drift_m : tuple of float
        Mean wind drift E[f_w·w·t_im] (east, north) [m] (rate- and harm-weighted).
    """

    values: np.ndarray
    radius: int
    headings_deg: np.ndarray
    draws: int
    total: float
    total_rse: float
    mean_drift_m: tuple[float, float]
    offsets: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(
        repr=False, default_factory=list
    )

    @property
    def nonzero(self) -> int:
        """Largest number of non-zero cells of a heading's kernel."""
        return int(max((self.values[k] > 0).sum() for k in range(self.values.shape[0])))


def map_kernel(
    modes: Sequence[ModeImpacts],
    wind_east: np.ndarray,
    wind_north: np.ndarray,
    wind_factor: float,
    headings: int,
    resolution_m: float,
    frame: np.ndarray | None = None,
) -> MapKernel:
    """Bin every mode's impacts into grid cells for each heading bin (eq. 10.2).

    Parameters
    ----------
    modes : sequence of ModeImpacts
        Each with N draws (the common random numbers).
    wind_east, wind_north : ndarray, shape (N,)
        Wind of each draw (where the air goes) [m/s].
    wind_factor : float
        Height factor on the wind speed at the map's altitude [-].
    headings : int
        Heading bins; bin k is centred on k·360°/N clockwise from north.
    resolution_m : float
        Cell size [grid m].
    frame : ndarray (2, 2), optional
        d[x, y]/d[east, north] [grid m / m] (scale factor and meridian convergence); identity
        when None.
    """
    if not modes:
        raise ParameterError("at least one failure mode is needed", "modes")
    frame = np.eye(2) if frame is None else np.asarray(frame, dtype=float)
    n = int(wind_east.size)
    theta = np.radians(heading_centres_deg(headings))
    offsets: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # per heading: (dr, dc, w)
    radius = 0
    per_draw_total = np.zeros(n)
    drift = np.zeros(2)
    weight_sum = 0.0
    for mode in modes:
        per_draw_total += mode.rate_per_flight_hour * mode.harm_m2
        w = mode.rate_per_flight_hour * mode.harm_m2
        de = wind_factor * wind_east * mode.fall_time_s
        dn = wind_factor * wind_north * mode.fall_time_s
        drift += [float(np.sum(w * de)), float(np.sum(w * dn))]
        weight_sum += float(np.sum(w))
    for k in range(headings):
        ce, cn = math.sin(theta[k]), math.cos(theta[k])
        rows, cols, weights = [], [], []
        for mode in modes:
            east = (
                mode.along_m * ce + mode.cross_m * cn + wind_factor * wind_east * mode.fall_time_s
            )
            north = (
                mode.along_m * cn - mode.cross_m * ce + wind_factor * wind_north * mode.fall_time_s
            )
            gx = frame[0, 0] * east + frame[0, 1] * north
            gy = frame[1, 0] * east + frame[1, 1] * north
            cols.append(np.floor(gx / resolution_m + 0.5).astype(np.int64))
            rows.append(np.floor(-gy / resolution_m + 0.5).astype(np.int64))
            weights.append(mode.rate_per_flight_hour * mode.harm_m2 / n)
        dr, dc, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
        offsets.append((dr, dc, w))
        radius = max(radius, int(np.abs(dr).max()), int(np.abs(dc).max()))
    size = 2 * radius + 1
    values = np.zeros((headings, size, size))
    for k, (dr, dc, w) in enumerate(offsets):
        np.add.at(values[k], (dr + radius, dc + radius), w)
    mean = float(per_draw_total.mean())
    rse = float(per_draw_total.std(ddof=1) / (mean * math.sqrt(n))) if mean > 0 else 0.0
    mean_drift = (drift / weight_sum) if weight_sum > 0 else np.zeros(2)
    return MapKernel(
        values=values,
        radius=radius,
        headings_deg=heading_centres_deg(headings),
        draws=n,
        total=mean,
        total_rse=rse,
        mean_drift_m=(float(mean_drift[0]), float(mean_drift[1])),
        offsets=offsets,
    )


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


# ------------------------------------------------------------------------------ correlation
@njit(cache=True, parallel=True, fastmath=_FASTMATH)
def _direct_sums(density, rows, cols, weights, out):  # pragma: no cover - compiled
    height, width = out.shape
    for r in prange(height):
        line = out[r]
        for q in range(weights.size):
            w = weights[q]
            src = density[r + rows[q]]
            c0 = cols[q]
            for c in range(width):
                line[c] += w * src[c0 + c]


def correlate(
    density: np.ndarray,
    kernel: np.ndarray,
    method: Literal["auto", "direct", "fft"] = "auto",
) -> np.ndarray:
    """Σ_Δ K(Δ)·ρ(c + Δ) over the interior of a padded density grid (eq. 10.2).

    Parameters
    ----------
    density : ndarray, shape (h + 2R, w + 2R)
        People/m², NaN = nodata (propagates to every cell whose kernel support touches it).
    kernel : ndarray, shape (2R+1, 2R+1)
    method : {"auto", "direct", "fft"}
        Direct sums over the non-zero kernel cells, or FFT; ``auto`` takes direct sums up to
        :data:`DIRECT_MAX_NONZERO` non-zero cells.

    Returns
    -------
    ndarray, shape (h, w), float64
    """
    size = kernel.shape[0]
    height, width = density.shape[0] - size + 1, density.shape[1] - size + 1
    rows, cols = np.nonzero(kernel)
    if method == "auto":
        method = "direct" if rows.size <= DIRECT_MAX_NONZERO else "fft"
    out = np.zeros((height, width))
    if rows.size == 0:
        nan = np.isnan(density)
        if nan.any():  # nothing lands anywhere, yet nodata under the kernel's centre is unknown
            r = size // 2
            out[nan[r : r + height, r : r + width]] = np.nan
        return out
    if method == "direct":
        _direct_sums(
            np.ascontiguousarray(density, dtype=np.float64),
            rows.astype(np.int64),
            cols.astype(np.int64),
            np.ascontiguousarray(kernel[rows, cols], dtype=np.float64),
            out,
        )
        return out
    from scipy import fft

    nan = np.isnan(density)
    filled = np.where(nan, 0.0, density)
    shape = (
        fft.next_fast_len(density.shape[0], real=True),
        fft.next_fast_len(density.shape[1], real=True),
    )
    spectrum = fft.rfft2(filled, shape, workers=-1)
    flipped = kernel[::-1, ::-1]
    full = fft.irfft2(spectrum * fft.rfft2(flipped, shape, workers=-1), shape, workers=-1)
    out = full[size - 1 : size - 1 + height, size - 1 : size - 1 + width]
    support = (flipped > 0).astype(np.float64)
    support_spectrum = fft.rfft2(support, shape, workers=-1)
    # cells with no person (or no nodata) under the kernel's support are exactly 0 (NaN)
    for mask, value in ((density > 0, 0.0), (nan, np.nan)):
        if value == 0.0 or mask.any():
            hits = fft.irfft2(
                fft.rfft2(mask.astype(np.float64), shape, workers=-1) * support_spectrum,
                shape,
                workers=-1,
            )[size - 1 : size - 1 + height, size - 1 : size - 1 + width]
            if value == 0.0:
                out = np.where(hits > 0.5, np.maximum(out, 0.0), 0.0)
            else:
                out[hits > 0.5] = np.nan
    return np.ascontiguousarray(out)


# ------------------------------------------------------------------------------ the map
@dataclass(frozen=True)
class MapProblem:
    """Everything a risk map needs, as library objects.

    Parameters
    ----------
    area : Area
    resolution_m : float
        Cell size [m].
    altitude_m, speed_mps : float
        Height above ground [m] and speed [m/s] of the flights the map is for.
    headings : int
        Heading bins.
    descent : DescentSetup
    wind : object
        A wind model (``sample(n, rng)``).
    population : PopulationRaster
    harm : HarmModel
    event_rate_per_flight_hour : float
        λ of the ballistic mode [1/h].
    draws, seed : int
    wind_height_factor : callable, optional
    exclude : Area, optional
    max_cells, max_cells_tiled : int
        The largest grid mapped in one block / in tiles [cells] (a tiled map's parent process
        holds one byte per cell for the area mask, and one for the excluded cells).
    extra_modes : callable, optional
        ``extra_modes(draws) -> list[ModeImpacts]``: further failure modes at the map's speed
        and altitude from the same draws (summed into the kernel with their rates).
    method : {"auto", "direct", "fft"}
    """

    area: Area
    resolution_m: float
    altitude_m: float
    speed_mps: float
    headings: int
    descent: DescentSetup
    wind: Any
    population: PopulationRaster
    harm: HarmModel
    event_rate_per_flight_hour: float
    target_fatalities_per_flight_hour: float = 1e-6
    draws: int = 10_000
    seed: int = 1
    wind_height_factor: Callable[[np.ndarray], np.ndarray] | None = None
    exclude: Area | None = None
    max_cells: int = 16_000_000
    max_cells_tiled: int = 200_000_000
    extra_modes: Callable[[Draws], list[ModeImpacts]] | None = None
    method: Literal["auto", "direct", "fft"] = "auto"


@dataclass(frozen=True)
class MapStatistics:
    """What map_summary.json reports of a map, reduced over a block of cells (docs/model.md
    §18): blocks reduce independently and :meth:`combine` joins them, so a tiled map needs no
    full-area array for its summary.

    A cell *has a value* when it is in the area and its mean over headings is finite.

    Attributes
    ----------
    cells_in_area, cells_with_value : int
        [count]
    area_in_m2, area_with_value_m2 : float
        True area of those cells [m²].
    area_above_mean_m2, area_above_worst_m2 : float
        True area of the cells with a value whose mean / worst heading exceeds the target [m²].
    sum_of_means : float
        Σ over the cells with a value of the mean over headings, in float64 [1/h].
    maximum : (value, row, col, heading) or None
        The largest value of any heading over the cells with a value [1/h], its cell (the first
        in row-major order of the whole grid on ties) and heading bin (the first on ties).
    """

    cells_in_area: int
    cells_with_value: int
    area_in_m2: float
    area_with_value_m2: float
    area_above_mean_m2: float
    area_above_worst_m2: float
    sum_of_means: float
    maximum: tuple[float, int, int, int] | None

    @classmethod
    def of_block(
        cls,
        values: np.ndarray,
        inside: np.ndarray,
        area_m2: np.ndarray,
        target: float,
        origin: tuple[int, int] = (0, 0),
        *,
        mean_worst: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> MapStatistics:
        """The statistics of one block.

        Parameters
        ----------
        values : ndarray, shape (H, rows, cols)
            [1/h], NaN outside the area.
        inside : ndarray of bool, shape (rows, cols)
        area_m2 : ndarray, shape (rows, cols)
            True cell areas [m²].
        target : float
            [1/h]
        origin : (row, col)
            The block's first cell in the whole grid.
        mean_worst : (ndarray, ndarray), optional
            :func:`mean_and_worst` of ``values`` when the caller has it already.
        """
        mean, worst = mean_and_worst(values) if mean_worst is None else mean_worst
        valid = inside & np.isfinite(mean)
        maximum = None
        if valid.any():
            cell = int(np.argmax(np.where(valid, worst, -np.inf)))
            r, c = divmod(cell, values.shape[2])
            k = int(np.argmax(values[:, r, c]))
            maximum = (float(values[k, r, c]), origin[0] + r, origin[1] + c, k)
        return cls(
            cells_in_area=int(inside.sum()),
            cells_with_value=int(valid.sum()),
            area_in_m2=float(area_m2[inside].sum()),
            area_with_value_m2=float(area_m2[valid].sum()),
            area_above_mean_m2=float(area_m2[valid & (mean > target)].sum()),
            area_above_worst_m2=float(area_m2[valid & (worst > target)].sum()),
            sum_of_means=float(mean[valid].sum(dtype=np.float64)),
            maximum=maximum,
        )

    @classmethod
    def combine(cls, parts: Sequence[MapStatistics]) -> MapStatistics:
        """The statistics of disjoint blocks together (sums in the order given)."""
        tops = [p.maximum for p in parts if p.maximum is not None]
        return cls(
            cells_in_area=sum(p.cells_in_area for p in parts),
            cells_with_value=sum(p.cells_with_value for p in parts),
            area_in_m2=math.fsum(p.area_in_m2 for p in parts),
            area_with_value_m2=math.fsum(p.area_with_value_m2 for p in parts),
            area_above_mean_m2=math.fsum(p.area_above_mean_m2 for p in parts),
            area_above_worst_m2=math.fsum(p.area_above_worst_m2 for p in parts),
            sum_of_means=math.fsum(p.sum_of_means for p in parts),
            maximum=min(tops, key=lambda m: (-m[0], m[1], m[2])) if tops else None,
        )

    def share_above_target(self) -> dict[str, float]:
        """Share of the area with a value above the target, mean and worst heading [-]."""
        if self.area_with_value_m2 <= 0:
            return {"mean_heading": 0.0, "worst_heading": 0.0}
        return {
            "mean_heading": self.area_above_mean_m2 / self.area_with_value_m2,
            "worst_heading": self.area_above_worst_m2 / self.area_with_value_m2,
        }

    @property
    def mean_value(self) -> float:
        """Mean over the cells with a value of the mean over headings [1/h] (0 without any)."""
        return self.sum_of_means / self.cells_with_value if self.cells_with_value else 0.0


@dataclass(frozen=True, kw_only=True)
class MapResult:
    """What every finished risk map has, in memory (:class:`RiskMap`) or in tiles on disk
    (:class:`riskroute.engine.map_tiles.TiledRiskMap`).

    Attributes
    ----------
    grid : MapGrid
    kernel : MapKernel
    excluded : ndarray of bool, shape (height, width)
    target_fatalities_per_flight_hour : float
    statistics : MapStatistics
    density : ndarray
        People/m² on a padded window around ``density_origin`` (the whole padded grid for an
        untiled map) [1/m²], for :meth:`rse_at`.
    pad : int
        Kernel radius [cells].
    modes : list of str
    extras : dict
        ``method``, ``coverage``, ``timings_s`` (and ``tiles``, ``tile_cells``,
        ``worker_peak_rss_mb`` for a tiled map).
    density_origin : (row, col)
        The map cell whose padded window ``density`` starts at.
    """

    grid: MapGrid
    kernel: MapKernel
    excluded: np.ndarray
    target_fatalities_per_flight_hour: float
    statistics: MapStatistics
    density: np.ndarray
    pad: int
    modes: list[str]
    extras: dict = field(default_factory=dict)
    density_origin: tuple[int, int] = (0, 0)

    @property
    def headings(self) -> int:
        """Heading bins [count]."""
        return int(self.kernel.headings_deg.size)

    def rse_at(self, row: int, col: int, heading: int) -> float:
        """Monte Carlo relative standard error of the map value at one cell and heading [-]."""
        dr, dc, w = self.kernel.offsets[heading]
        p = self.pad
        r0, c0 = self.density_origin
        rho = self.density[row - r0 + p + dr, col - c0 + p + dc]
        modes = len(w) // self.kernel.draws
        g = (w * rho).reshape(modes, self.kernel.draws).sum(axis=0)
        mean = float(np.nanmean(g))
        if not (mean > 0):
            return 0.0
        return float(np.nanstd(g, ddof=1) / (mean * math.sqrt(g.size)))

    def mean_worst_rows(self, row0: int, row1: int) -> tuple[np.ndarray, np.ndarray]:
        """Mean and worst heading of rows ``row0:row1`` [1/h], float32, shape (rows, width)."""
        raise NotImplementedError

    def tiles_in(self, folder: Path) -> tuple[Any, ...]:
        """The map as tile GeoTIFFs in ``folder`` (:class:`riskroute.engine.map_tiles.MapTile`,
        row-major; band 1 mean, band 2 worst, band 3 + k heading bin k), for a VRT mosaic."""
        raise NotImplementedError


@dataclass(frozen=True, kw_only=True)
class RiskMap(MapResult):
    """A finished risk map in memory.

    Attributes
    ----------
    values : ndarray, shape (H, height, width), float32
        Fatalities per flight hour for heading bin k [1/h]; NaN outside the area or where the
        footprint touches nodata.
    """

    values: np.ndarray

    @property
    def mean(self) -> np.ndarray:
        """Mean over the heading bins [1/h], shape (height, width)."""
        return self.values.mean(axis=0)

    @property
    def worst(self) -> np.ndarray:
        """Worst heading bin [1/h], shape (height, width)."""
        return self.values.max(axis=0)

    def mean_worst_rows(self, row0: int, row1: int) -> tuple[np.ndarray, np.ndarray]:
        return mean_and_worst(self.values[:, row0:row1])

    def tiles_in(self, folder: Path) -> tuple[Any, ...]:
        """The whole map as one tile GeoTIFF in ``folder``."""
        from riskroute.engine.map_tiles import MapTile, tile_name, write_tile_geotiff

        folder.mkdir(parents=True, exist_ok=True)
        window = (0, 0, self.grid.height, self.grid.width)
        tile = MapTile(window, folder / tile_name(window))
        write_tile_geotiff(
            tile.path,
            self.values,
            mean_and_worst(self.values),
            self.grid.crs.to_wkt(),
            self.grid.transform,
            band_descriptions(self.kernel.headings_deg),
        )
        return (tile,)


def compute_risk_map(
    problem: MapProblem,
    progress: Callable[[int, int], None] | None = None,
    *,
    tile_cells: int | None = None,
    tile_dir: str | os.PathLike[str] | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
) -> MapResult:
    """The risk map of an area (eqs. 10.1–10.2), whole or in tiles (docs/model.md §18).

    Parameters
    ----------
    problem : MapProblem
    progress : callable, optional
        ``progress(done, total)`` per heading (whole) or per tile (tiled).
    tile_cells : int, optional
        Tile side [cells]: the grid is cut into tiles of at most ``tile_cells`` × ``tile_cells``
        cells, each a Dask task (:func:`riskroute.scale.run_tasks`) that resamples only its
        block plus a halo of the kernel radius and correlates it with the shared kernel; the
        result equals the whole map (the halo holds every cell a footprint reaches) and is
        written by its task as one GeoTIFF into ``tile_dir``. None: one block in this process.
    tile_dir : path, optional
        Folder the tile tasks write their GeoTIFFs into (needed with ``tile_cells``; on a
        cluster, on storage every worker shares).
    scheduler, workers
        Where the tile tasks run (:func:`riskroute.scale.run_tasks`).

    Returns
    -------
    RiskMap or riskroute.engine.map_tiles.TiledRiskMap
        In memory (untiled) or in tiles on disk (tiled).

    Raises
    ------
    ParameterError
        ``resolution_m`` giving more than ``max_cells`` cells (``max_cells_tiled`` in tiles);
        ``tile_dir`` missing with ``tile_cells``.
    InputError
        The area does not overlap the population raster.
    NonFiniteTablesError
        The descent or harm is not finite (absurd inputs).
    """
    if tile_cells is not None and tile_dir is None:
        raise ParameterError("a tiled map is written in tiles: give their folder", "tile_dir")
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = timings.get(stage, 0.0) + now - clock
        clock = now

    tiled = tile_cells is not None
    grid, excluded = map_grid(
        problem.area,
        problem.resolution_m,
        problem.max_cells_tiled if tiled else problem.max_cells,
        problem.exclude,
        tiles_hint=None if tiled else problem.max_cells_tiled,
    )
    lap("grid")
    draws = draw_common_numbers(problem.draws, problem.seed, problem.descent.inputs, problem.wind)
    modes = [
        ballistic_impacts(
            problem.descent,
            problem.harm,
            draws,
            problem.speed_mps,
            problem.altitude_m,
            problem.event_rate_per_flight_hour,
        )
    ]
    if problem.extra_modes is not None:
        modes += problem.extra_modes(draws)
    factor = 1.0
    if problem.wind_height_factor is not None:
        factor = float(np.asarray(problem.wind_height_factor(np.array([problem.altitude_m])))[0])
    kernel = map_kernel(
        modes,
        draws.wind_east,
        draws.wind_north,
        factor,
        problem.headings,
        grid.resolution_m,
        grid.frame,
    )
    lap("kernel")
    if tile_cells is not None:
        from riskroute.engine.map_tiles import tiled_map

        assert tile_dir is not None
        return tiled_map(
            problem,
            grid,
            excluded,
            kernel,
            [m.name for m in modes],
            lap,
            timings,
            tile_cells=tile_cells,
            tile_dir=Path(tile_dir),
            scheduler=scheduler,
            workers=workers,
            progress=progress,
        )
    density, coverage = resample_population(problem.population, grid, kernel.radius)
    lap("population")
    values = np.empty((problem.headings, grid.height, grid.width), dtype=np.float32)
    method = problem.method
    if method == "auto":
        method = "direct" if kernel.nonzero <= DIRECT_MAX_NONZERO else "fft"
    for k in range(problem.headings):
        values[k] = correlate(density, kernel.values[k], method)
        if progress is not None:
            progress(k + 1, problem.headings)
    values[:, ~grid.inside] = np.nan
    lap("correlation")
    statistics = MapStatistics.of_block(
        values, grid.inside, grid.cell_area_m2(), problem.target_fatalities_per_flight_hour
    )
    return RiskMap(
        grid=grid,
        values=values,
        kernel=kernel,
        excluded=excluded,
        target_fatalities_per_flight_hour=problem.target_fatalities_per_flight_hour,
        statistics=statistics,
        density=density,
        pad=kernel.radius,
        modes=[m.name for m in modes],
        extras={"method": method, "coverage": coverage, "timings_s": timings},
    )
