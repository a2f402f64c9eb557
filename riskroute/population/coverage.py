"""Whether a route lies on a population raster, on valid cells (docs/model.md §5)."""

from __future__ import annotations

import math

import numpy as np
from rasterio.windows import Window

from riskroute.errors import InputError
from riskroute.formatting import format_lonlat
from riskroute.population.raster import PopulationRaster, PopulationValueError

__all__ = ["check_route_on_raster", "people_near_route", "total_people", "within_distance"]


def check_route_on_raster(
    raster: PopulationRaster, lon: np.ndarray, lat: np.ndarray, distance_m: np.ndarray
) -> np.ndarray:
    """Refuse route samples off the raster or on nodata; return the density under them.

    Parameters
    ----------
    raster : PopulationRaster
    lon, lat : ndarray, shape (n,)
        WGS84 longitude and latitude of the route samples [deg].
    distance_m : ndarray, shape (n,)
        Distance of each sample along the route [m] (for the message).

    Returns
    -------
    ndarray, shape (n,)
        Density under each sample [people/m²] (:meth:`PopulationRaster.density_at`).

    Raises
    ------
    InputError
        At the raster file and the first bad sample's coordinate: a sample outside the raster.
    PopulationValueError
        (an ``InputError``) A sample on nodata under policy ``"error"``; ``parameter`` is
        ``"nodata"``.
    """
    lon = np.asarray(lon, dtype=np.float64)
    lat = np.asarray(lat, dtype=np.float64)
    cols, rows = raster.lonlat_to_pixel(lon, lat)
    off = ~raster.raster_contains_pixels(cols, rows)
    if off.any():
        i = int(np.argmax(off))
        if _swapped_lands_on(raster, lon, lat):
            advice = (
                "the coordinates look swapped: read as (lon, lat) = (lat, lon) the route lies "
                "on the raster; give longitude and latitude in their own columns"
            )
        else:
            advice = "use a raster that covers the route and its impact footprint"
        raise InputError(
            f"the route leaves the population raster ({int(off.sum())} of {off.size} samples "
            f"outside it, first at {float(distance_m[i]):.0f} m along the route); {advice}",
            file=raster.path,
            where=format_lonlat(lon[i], lat[i], decimals=6),
        )
    density = np.asarray(raster.density_at(lon, lat), dtype=np.float64)
    if np.isnan(density).any():
        i = int(np.argmax(np.isnan(density)))
        raise PopulationValueError(
            f"nodata under the route at {float(distance_m[i]):.0f} m along it; nodata is not zero "
            "people:",
            parameter="nodata",
            file=raster.path,
            where=format_lonlat(lon[i], lat[i], decimals=6),
        )
    return density


def _swapped_lands_on(raster: PopulationRaster, lon: np.ndarray, lat: np.ndarray) -> bool:
    """Whether the samples with longitude and latitude exchanged all lie on the raster."""
    if not (np.all(np.abs(lon) <= 90.0) and np.all(np.abs(lat) <= 180.0)):
        return False
    try:
        cols, rows = raster.lonlat_to_pixel(lat, lon)
    except (ValueError, ArithmeticError):  # pragma: no cover - projection failure
        return False
    return bool(np.all(raster.raster_contains_pixels(cols, rows)))


def people_near_route(
    raster: PopulationRaster, lon: np.ndarray, lat: np.ndarray, radius_m: float
) -> float:
    """People living within ``radius_m`` of the route samples (cell centres) [people].

    The cells are those of the window around the samples whose centre lies within
    ``radius_m`` of a cell that holds a sample (a Euclidean distance transform in metres with
    the raster's local cell size); nodata counts as no people. Used to state the people
    inside the impact footprint (docs/model.md §9.4).
    """
    lon = np.asarray(lon, dtype=np.float64)
    lat = np.asarray(lat, dtype=np.float64)
    cols, rows = raster.lonlat_to_pixel(lon, lat)
    res_col, res_row = raster.resolution_m
    pad_c = math.ceil(radius_m / res_col) + 1
    pad_r = math.ceil(radius_m / res_row) + 1
    c0 = max(int(np.floor(cols.min())) - pad_c, 0)
    r0 = max(int(np.floor(rows.min())) - pad_r, 0)
    c1 = min(int(np.floor(cols.max())) + pad_c + 1, raster.width)
    r1 = min(int(np.floor(rows.max())) + pad_r + 1, raster.height)
    if c1 <= c0 or r1 <= r0:
        return 0.0
    window = Window(c0, r0, c1 - c0, r1 - r0)
    hit = np.zeros((r1 - r0, c1 - c0), dtype=bool)
    ci = np.clip(np.floor(cols).astype(int) - c0, 0, c1 - c0 - 1)
    ri = np.clip(np.floor(rows).astype(int) - r0, 0, r1 - r0 - 1)
    hit[ri, ci] = True
    near = within_distance(hit, (res_row, res_col), radius_m)
    people = np.nan_to_num(raster.read_density(window)) * raster.cell_area_window(window)
    return float(np.sum(people[near]))


#: above this many shifted cells [-], :func:`within_distance` uses scipy's distance transform
MAX_SHIFTED_CELLS = 20_000_000


def within_distance(hit: np.ndarray, sampling: tuple[float, float], radius: float) -> np.ndarray:
    """Cells whose centre lies within ``radius`` of a cell where ``hit`` is True.

    The same mask as ``scipy.ndimage.distance_transform_edt(~hit, sampling=sampling) <=
    radius``, without scipy.ndimage's import (≈ 0.2 s, with scipy.special; docs/benchmarks.md,
    "Start-up"): the squared distance to the nearest hit, ``(dr·s_r)² + (dc·s_c)²`` with the
    same roundings as scipy's (each product, its square, then the sum), is minimised over the
    row offsets, then over the column offsets (separable: the minimum over both is the minimum
    over rows of the minimum over columns), each within ``radius`` plus one cell. Hits farther
    than that cannot be within ``radius``. For many offsets × cells, scipy's transform itself.

    Parameters
    ----------
    hit : numpy.ndarray of bool, shape (rows, cols)
        Cells that hold a route sample [-]; at least one.
    sampling : (float, float)
        Cell size along the rows and along the columns [m].
    radius : float
        Distance [m].

    Returns
    -------
    numpy.ndarray of bool, shape (rows, cols)
        True where the distance from the cell centre to the nearest hit's centre ≤ ``radius``.
    """
    s_r, s_c = float(sampling[0]), float(sampling[1])
    n_r, n_c = hit.shape
    k_r = min(math.ceil(radius / s_r) + 1, n_r - 1)
    k_c = min(math.ceil(radius / s_c) + 1, n_c - 1)
    if (2 * k_r + 2 * k_c + 2) * hit.size > MAX_SHIFTED_CELLS:
        from scipy.ndimage import distance_transform_edt

        return np.asarray(distance_transform_edt(~hit, sampling=(s_r, s_c)) <= radius)
    # squared distance along the rows to the nearest hit in the same column
    rows = np.full(hit.shape, np.inf)
    for dr in range(-k_r, k_r + 1):
        d = float(dr) * s_r
        term = d * d
        # cell (r, c) with a hit at (r + dr, c)
        src = hit[max(dr, 0) : n_r + min(dr, 0)]
        dst = rows[max(-dr, 0) : n_r + min(-dr, 0)]
        np.minimum(dst, np.where(src, term, np.inf), out=dst)
    squared = np.full(hit.shape, np.inf)
    for dc in range(-k_c, k_c + 1):
        d = float(dc) * s_c
        term = d * d
        src = rows[:, max(dc, 0) : n_c + min(dc, 0)]
        dst = squared[:, max(-dc, 0) : n_c + min(-dc, 0)]
        np.minimum(dst, src + term, out=dst)
    return np.asarray(np.sqrt(squared) <= radius)


#: largest raster [cells] whose total is summed for the summary (bigger ones take too long)
MAX_TOTAL_CELLS = 50_000_000


#: totals summed in this process, by (file SHA-256, units, nodata policy, band): a fleet's
#: routes, a check of many configs and the runs of one process share a raster, whose sum was a
#: fifth of a short run; the file's hash is the one its provenance records
_TOTALS: dict[tuple[str | None, str, str, int], float] = {}
_TOTALS_KEPT = 32


def total_people(raster: PopulationRaster, block: int = 1024) -> float | None:
    """Σ density × true cell area over the whole raster [people] (nodata: none); None for a
    raster of more than :data:`MAX_TOTAL_CELLS` cells, and for one read by URL (the sum would
    download the whole file). Summed once per file content and reading in a process."""
    if raster.width * raster.height > MAX_TOTAL_CELLS or isinstance(raster.path, str):
        return None
    # a local file here (a URL returned above), so the hash is never None
    key = (raster.sha256(), raster.units, raster.nodata_policy, raster.band)
    if key in _TOTALS:
        return _TOTALS[key]
    total = 0.0
    for r0 in range(0, raster.height, block):
        for c0 in range(0, raster.width, block):
            window = Window(c0, r0, min(block, raster.width - c0), min(block, raster.height - r0))
            density = np.nan_to_num(raster.read_density(window))
            total += float(np.sum(density * raster.cell_area_window(window), dtype=np.float64))
    if len(_TOTALS) >= _TOTALS_KEPT:
        _TOTALS.pop(next(iter(_TOTALS)))
    _TOTALS[key] = total
    return total
