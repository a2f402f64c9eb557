"""Raster cells against SORA polygons in the route's local metric frame (``docs/model.md`` §11.1).

:class:`MetricFrame` is the UTM zone of the route (:func:`riskroute.route.utm_crs_for` of the
route's centre) with its transformers; :func:`cells_touching` gives, for the raster window around
a polygon, each cell's density, true area and the share of its area inside the polygon.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pyproj

__all__ = ["CellsInPolygon", "MetricFrame", "cells_touching", "quad_areas"]


@dataclass(frozen=True)
class MetricFrame:
    """A local metric CRS and its WGS84 transformers (always_xy: lon, lat ↔ east, north [m])."""

    crs: pyproj.CRS
    to_metric: pyproj.Transformer
    to_lonlat: pyproj.Transformer

    @classmethod
    def utm_of(cls, lon: np.ndarray, lat: np.ndarray) -> MetricFrame:
        """The UTM zone of the centre of the points' bounding box [deg, EPSG:4326]."""
        from riskroute.route import utm_crs_for

        lon, lat = np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
        crs = utm_crs_for(
            0.5 * (float(np.min(lon)) + float(np.max(lon))),
            0.5 * (float(np.min(lat)) + float(np.max(lat))),
        )
        return cls(
            crs=crs,
            to_metric=pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True),
            to_lonlat=pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True),
        )

    def polygon_to_lonlat(self, geometry: Any) -> Any:
        """A shapely geometry from the metric frame to lon/lat [deg]."""
        import shapely  # on use (≈ 0.02–0.04 s): a run without a SORA volume does not pay

        return shapely.transform(
            geometry, lambda xy: np.column_stack(self.to_lonlat.transform(xy[:, 0], xy[:, 1]))
        )


@dataclass(frozen=True)
class CellsInPolygon:
    """The cells of a raster window around a polygon (arrays of the window's shape).

    Attributes
    ----------
    row_off, col_off : int
        The window's offset in the raster [cells].
    density_per_m2 : ndarray
        Density [people/m²], NaN at nodata (policy ``error``).
    true_area_m2 : ndarray
        Cell area on the ellipsoid [m²].
    frame_area_m2 : ndarray
        Cell area in the metric frame [m²].
    fraction : ndarray
        Share of the cell's area inside the polygon [-], in [0, 1].
    """

    row_off: int
    col_off: int
    density_per_m2: np.ndarray
    true_area_m2: np.ndarray
    frame_area_m2: np.ndarray
    fraction: np.ndarray

    @property
    def people(self) -> np.ndarray:
        """People of each cell inside the polygon (0 at nodata) [people]."""
        people = self.density_per_m2 * self.true_area_m2 * self.fraction
        return np.where(np.isfinite(people), people, 0.0)


def _boundary_points(polygon: Any, frame: MetricFrame, n: int = 64) -> tuple[Any, Any]:
    """lon/lat of the polygon's vertices and of points along its bounding box."""
    import shapely

    x0, y0, x1, y1 = polygon.bounds
    t = np.linspace(0.0, 1.0, n)
    bx = np.concatenate([x0 + t * (x1 - x0), np.full(n, x1), x1 - t * (x1 - x0), np.full(n, x0)])
    by = np.concatenate([np.full(n, y0), y0 + t * (y1 - y0), np.full(n, y1), y1 - t * (y1 - y0)])
    coords = shapely.get_coordinates(polygon)
    x = np.concatenate([bx, coords[:, 0]])
    y = np.concatenate([by, coords[:, 1]])
    return frame.to_lonlat.transform(x, y)


def quad_areas(ring: np.ndarray) -> np.ndarray:
    """Areas of quadrilaterals, as GEOS computes a polygon's area (the same bits) [m²].

    GEOS's ``Area::ofRingSigned`` (shoelace with the x coordinates taken relative to the first
    vertex, summed in ring order, halved): for the closed ring p0 p1 p2 p3 p0,
    ``|((x1 - x0)(y0 - y2) + (x2 - x0)(y1 - y3) + (x3 - x0)(y2 - y0)) / 2|``, the three terms
    added left to right as GEOS adds them. ``shapely.area(shapely.polygons(ring))`` without
    building the polygons.

    Parameters
    ----------
    ring : ndarray, shape (n, 4, 2)
        The corners of each quadrilateral in ring order [m].

    Returns
    -------
    ndarray, shape (n,)
        The areas [m²].
    """
    x, y = ring[..., 0], ring[..., 1]
    x0 = x[:, 0]
    total = (x[:, 1] - x0) * (y[:, 0] - y[:, 2])
    total = total + (x[:, 2] - x0) * (y[:, 1] - y[:, 3])
    total = total + (x[:, 3] - x0) * (y[:, 2] - y[:, 0])
    return np.abs(total / 2.0)


def _near_boundary(
    population: Any,
    polygon: Any,
    frame: MetricFrame,
    ex: np.ndarray,
    ey: np.ndarray,
    r0: int,
    c0: int,
) -> np.ndarray | None:
    """The window's cells that the polygon's boundary may cross (shape (h, w), bool).

    The boundary (every ring) is cut into pieces at most a quarter of the shortest cell edge
    long; each piece's end point, in raster pixels, marks its cell and the 8 around it. A piece
    that crosses a cell lies within an eighth of a cell edge of one of its end points, so every
    cell the boundary crosses is marked (and some that it does not: they are intersected
    exactly, like the crossed ones). None when a point has no pixel coordinates (then every
    cell is intersected).
    """
    import shapely

    edge = min(
        float(np.min(np.hypot(np.diff(ex, axis=1), np.diff(ey, axis=1)))),
        float(np.min(np.hypot(np.diff(ex, axis=0), np.diff(ey, axis=0)))),
    )
    if not edge > 0.0:
        return None
    points = shapely.get_coordinates(shapely.segmentize(polygon, 0.25 * edge))
    lon, lat = frame.to_lonlat.transform(points[:, 0], points[:, 1])
    cols, rows = population.lonlat_to_pixel(np.asarray(lon), np.asarray(lat))
    if not (np.isfinite(cols).all() and np.isfinite(rows).all()):
        return None
    h, w = ex.shape[0] - 1, ex.shape[1] - 1
    # cells -1..w (-1..h) of the window, offset by one; points beyond it land on that ring
    c = np.clip(np.floor(cols) - c0, -1, w).astype(np.intp) + 1
    r = np.clip(np.floor(rows) - r0, -1, h).astype(np.intp) + 1
    hit = np.zeros((h + 2, w + 2), dtype=bool)
    hit[r, c] = True
    near = np.zeros((h + 2, w + 2), dtype=bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            near[max(dr, 0) : h + 2 + min(dr, 0), max(dc, 0) : w + 2 + min(dc, 0)] |= hit[
                max(-dr, 0) : h + 2 + min(-dr, 0), max(-dc, 0) : w + 2 + min(-dc, 0)
            ]
    return near[1:-1, 1:-1]


def cells_touching(
    population: Any, polygon: Any, frame: MetricFrame, pad: int = 1
) -> CellsInPolygon:
    """The raster cells around ``polygon`` and the share of each inside it.

    Each cell is the quadrilateral of its four corners mapped into the metric frame (exact for a
    projected raster in that frame, and to well under a metre for a geographic raster's cells).
    Only the cells that the polygon's boundary may cross (:func:`_near_boundary`), or whose
    corners lie on both sides of it, are built as polygons and tested and intersected with
    shapely; each other cell lies wholly on one side, which its corners tell (inside: fraction
    1, outside: 0), and its area is :func:`quad_areas`. The result is the same, bit for bit, as
    testing and intersecting every cell (tests/unit/sora/test_sora_cells.py).

    Parameters
    ----------
    population : riskroute.population.PopulationRaster
        The open raster.
    polygon : shapely.Polygon or MultiPolygon
        In the metric frame [m].
    frame : MetricFrame
    pad : int
        Extra cells around the polygon's bounding window [cells], ≥ 1.

    Returns
    -------
    CellsInPolygon
        Empty arrays when the polygon misses the raster.
    """
    import shapely

    lon, lat = _boundary_points(polygon, frame)
    cols, rows = population.lonlat_to_pixel(np.asarray(lon), np.asarray(lat))
    window = population.window_for_pixel_bounds(
        float(np.nanmin(cols)),
        float(np.nanmin(rows)),
        float(np.nanmax(cols)),
        float(np.nanmax(rows)),
        pad=max(1, int(pad)),
    )
    h, w = int(window.height), int(window.width)
    r0, c0 = int(window.row_off), int(window.col_off)
    if h == 0 or w == 0:
        empty = np.zeros((0, 0))
        return CellsInPolygon(r0, c0, empty, empty, empty, empty)
    density = population.read_density(window)
    true_area = population.cell_area_window(window)
    cc, rr = np.meshgrid(np.arange(w + 1, dtype=float) + c0, np.arange(h + 1, dtype=float) + r0)
    clon, clat = population.pixel_to_lonlat(cc.ravel(), rr.ravel())
    ex, ey = frame.to_metric.transform(np.asarray(clon), np.asarray(clat))
    ex = np.asarray(ex).reshape(h + 1, w + 1)
    ey = np.asarray(ey).reshape(h + 1, w + 1)
    ring = np.stack(
        [
            np.stack([ex[:-1, :-1], ey[:-1, :-1]], axis=-1),
            np.stack([ex[:-1, 1:], ey[:-1, 1:]], axis=-1),
            np.stack([ex[1:, 1:], ey[1:, 1:]], axis=-1),
            np.stack([ex[1:, :-1], ey[1:, :-1]], axis=-1),
        ],
        axis=2,
    ).reshape(h * w, 4, 2)
    frame_area = quad_areas(ring)
    shapely.prepare(polygon)
    fraction = np.zeros(h * w)
    near = _near_boundary(population, polygon, frame, ex, ey, r0, c0)
    if near is None:
        tested = np.arange(h * w)
    else:
        corner = shapely.contains_xy(polygon, ex, ey)  # strictly inside
        corners = corner[:-1, :-1].astype(np.int8) + corner[:-1, 1:] + corner[1:, 1:]
        corners += corner[1:, :-1]
        fraction[(corners == 4).ravel()] = 1.0  # the cells not tested below keep it
        tested = np.flatnonzero((near | ((corners > 0) & (corners < 4))).ravel())
    cells = shapely.polygons(ring[tested])
    inside = shapely.contains_properly(polygon, cells)
    touching = shapely.intersects(polygon, cells)
    fraction[tested] = inside
    edge = ~inside & touching
    if edge.any():
        part = shapely.area(shapely.intersection(polygon, cells[edge]))
        fraction[tested[edge]] = np.clip(part / frame_area[tested[edge]], 0.0, 1.0)
    return CellsInPolygon(
        row_off=r0,
        col_off=c0,
        density_per_m2=density,
        true_area_m2=np.asarray(true_area, dtype=float).reshape(h, w),
        frame_area_m2=frame_area.reshape(h, w),
        fraction=fraction.reshape(h, w),
    )
