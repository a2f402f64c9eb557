"""The SORA cell fractions by brute force: every cell of the window built as a polygon, tested
and intersected with shapely (riskroute.sora.cells before it tested only the cells near the
polygon's boundary). The oracle of tests/unit/sora/test_sora_cells.py."""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from riskroute.sora.cells import _boundary_points


def cells_touching_every_cell(population: Any, polygon: Any, frame: Any, pad: int = 1) -> dict:
    """Window offset, frame areas and fractions of every cell (arrays of the window's shape)."""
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
    cells = shapely.polygons(ring)
    frame_area = shapely.area(cells)
    inside = shapely.contains_properly(polygon, cells)
    touching = shapely.intersects(polygon, cells)
    fraction = inside.astype(float)
    edge = np.flatnonzero(touching & ~inside)
    if edge.size:
        part = shapely.area(shapely.intersection(polygon, cells[edge]))
        fraction[edge] = np.clip(part / frame_area[edge], 0.0, 1.0)
    return {
        "row_off": r0,
        "col_off": c0,
        "frame_area_m2": frame_area.reshape(h, w),
        "fraction": fraction.reshape(h, w),
    }
