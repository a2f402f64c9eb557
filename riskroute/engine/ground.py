"""The ground step of the engine: terrain-aware height of fall and sheltering per cell.

docs/model.md §12. Without a terrain raster and a shelter raster the engine does not use this
module (the flat-ground path of :mod:`riskroute.engine.route_risk`, numbers unchanged). With
either, each chunk of samples gets per-draw rows of impact distance, fall time and A_c·P_F from
:func:`riskroute.engine._ground_kernels.ground_rows`, which the compiled route loop then reads
as if every sample sat on its own table node.

Tables (:class:`GroundTables`): the descent of every draw at each speed node the samples use and
at height-of-fall nodes ``heights`` (the flat plan's altitude nodes, so that a draw whose height
of fall equals its sample's height above ground reads exactly what the flat path reads, plus a
grid at :data:`TERRAIN_NODE_STEP_M` from 0 to the largest possible fall where no sample
interpolates), and A_c·P_F at each shelter node (the distinct values of the shelter raster when
there are at most :data:`MAX_SHELTER_NODES`; otherwise :data:`SHELTER_GRID`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from rasterio.windows import Window

from riskroute.descent import ballistic_descent
from riskroute.engine.draws import Draws
from riskroute.engine.tables import (
    MAX_TABLE_VALUE,
    DescentSetup,
    NodePlan,
    _drag_factors,
    _horizontal_speeds,
    all_finite,
    locate_on_nodes,
    non_finite_tables_error,
)
from riskroute.errors import InputError
from riskroute.formatting import format_lonlat
from riskroute.ground import ShelterRaster, TerrainRaster, terrain_clearance_error
from riskroute.harm import DalamagkidisFatality, HarmModel
from riskroute.route import RouteSamples

__all__ = [
    "MAX_SHELTER_NODES",
    "SHELTER_GRID",
    "TERRAIN_NODE_STEP_M",
    "TERRAIN_TOLERANCE_M",
    "GroundStep",
    "GroundTables",
]

#: spacing of the height-of-fall nodes added for terrain [m] (error: docs/model.md §12.2)
TERRAIN_NODE_STEP_M = 2.0
#: most height-of-fall nodes
MAX_HEIGHT_NODES = 513
#: tolerance on the height of fall [m] of the bisection where the closed form does not apply (a
#: fall into the terrain window's outer half-cell, docs/model.md §12.1)
TERRAIN_TOLERANCE_M = 1e-6
#: a shelter raster with at most this many distinct values uses them as nodes (exact)
MAX_SHELTER_NODES = 64
#: shelter nodes of a raster with more distinct values (linear interpolation between them)
SHELTER_GRID = np.concatenate([[0.01], np.round(np.arange(0.05, 1.0001, 0.05), 10)])
#: draws × samples per chunk of the ground step (four float64 rows each)
GROUND_CHUNK_ELEMENTS = 2**21


@dataclass(frozen=True)
class GroundTables:
    """Descent and harm of every draw at (speed node, height node) and shelter nodes.

    ``distance``, ``fall_time``: (K, L, N) float32 [m], [s]; ``harm``: (S, K, L, N) float32
    [m²]; ``speed_rows[k]`` is the table row of speed node k (−1 where unused); ``node_step``
    (K, L) the largest ``|Δd| + |w| |Δt|`` of any draw from height node l to l + 1 [m] (with
    terrain; it bounds how far an impact point moves between nodes, docs/model.md §12.1).
    """

    heights: np.ndarray
    shelter_nodes: np.ndarray
    speed_rows: np.ndarray
    distance: np.ndarray
    fall_time: np.ndarray
    harm: np.ndarray
    node_step: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((1, 1)))

    def with_node_steps(self, wind_speed: np.ndarray) -> GroundTables:
        """These tables with ``node_step`` for draws of wind speed ``wind_speed`` [m/s]."""
        k, n_heights, _ = self.distance.shape
        step = np.zeros((k, n_heights))
        if n_heights > 1:
            d = np.abs(np.diff(self.distance.astype(np.float64), axis=1))
            t = np.abs(np.diff(self.fall_time.astype(np.float64), axis=1))
            step[:, :-1] = np.max(d + wind_speed * t, axis=2)
        return dataclasses.replace(self, node_step=step)

    def radii(
        self, rows0: np.ndarray, rows1: np.ndarray, fall: np.ndarray, wind_speed: np.ndarray
    ) -> np.ndarray:
        """Largest impact distance from each sample [m] of a fall of ``fall`` [m]: over the draws
        of its two speed rows ``rows0``, ``rows1`` at the first height node at or above the
        fall, the larger of the two; each distinct (row, node) evaluated once."""
        nodes = np.clip(np.searchsorted(self.heights, fall), 0, self.heights.size - 1)
        pairs = np.concatenate([np.stack([rows0, nodes], 1), np.stack([rows1, nodes], 1)])
        distinct, index = np.unique(pairs, axis=0, return_inverse=True)
        reach = np.array(
            [
                np.max(self.distance[row, node] + wind_speed * self.fall_time[row, node])
                for row, node in distinct
            ]
        )
        ends = reach[index.reshape(-1)].reshape(2, -1)
        return np.maximum(ends[0], ends[1])


def _extended_heights(plan: NodePlan, altitude_m: np.ndarray, top: float) -> np.ndarray:
    """Height nodes: plan nodes + grid to ``top``, without grid points inside a gap that a
    sample interpolates across (so that those samples keep the flat path's bracket)."""
    nodes = plan.altitude_nodes
    if top <= 0.0:
        return nodes
    n_grid = int(max(2, min(MAX_HEIGHT_NODES - nodes.size, np.ceil(top / TERRAIN_NODE_STEP_M) + 1)))
    grid = np.linspace(0.0, float(top), n_grid)
    index, weight = locate_on_nodes(altitude_m, nodes)
    keep = np.ones(grid.size, dtype=bool)
    for gap in np.unique(index[weight > 0.0]):
        keep &= ~((grid > nodes[gap]) & (grid < nodes[gap + 1]))
    return np.unique(np.round(np.concatenate([nodes, grid[keep]]), 9))


def _shelter_harm(harm: HarmModel, shelter: float) -> HarmModel:
    fatality = harm.fatality
    if not isinstance(fatality, DalamagkidisFatality):
        return harm
    return dataclasses.replace(harm, fatality=dataclasses.replace(fatality, shelter=float(shelter)))


def build_ground_tables(
    setup: DescentSetup,
    harm: HarmModel,
    draws: Draws,
    speed_nodes: np.ndarray,
    used_speeds: np.ndarray,
    heights: np.ndarray,
    shelter_nodes: np.ndarray,
) -> GroundTables:
    """Descent at every (used speed node, height node) and harm at every shelter node."""
    c = _drag_factors(setup, draws)
    aircraft = setup.aircraft
    k_count, l_count, n = used_speeds.size, heights.size, draws.n
    distance = np.empty((k_count, l_count, n), dtype=np.float32)
    fall_time = np.empty_like(distance)
    harm_table = np.empty((shelter_nodes.size, k_count, l_count, n), dtype=np.float32)
    fatalities = [_shelter_harm(harm, s).fatality for s in shelter_nodes]
    speed_rows = np.full(speed_nodes.size, -1, dtype=np.int64)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for row, k in enumerate(used_speeds):
            speed_rows[k] = row
            vx = _horizontal_speeds(setup, draws, speed_nodes[k])
            for start in range(0, l_count, 8):
                part = heights[start : start + 8]
                result = ballistic_descent(
                    part[:, None],
                    aircraft.mass_kg,
                    c[None, :],
                    vx[None, :],
                    draws.vertical_speed[None, :],
                    g=setup.gravity_mps2,
                    model=setup.model,
                )
                distance[row, start : start + part.size] = result.distance
                fall_time[row, start : start + part.size] = result.time
                # the area once, the probability per shelter node (the same bits as one
                # HarmModel per node)
                harm_table[:, row, start : start + part.size] = harm.expected_casualty_areas(
                    result.impact_speed,
                    result.impact_angle,
                    mass_kg=aircraft.mass_kg,
                    width_m=aircraft.width_m,
                    fatalities=fatalities,
                )
    return GroundTables(heights, shelter_nodes, speed_rows, distance, fall_time, harm_table)


def check_ground_tables(tables: GroundTables, speed_nodes: np.ndarray, setup: DescentSetup) -> None:
    """Refuse ground tables with NaN, inf or float32-overflowing entries, as
    :func:`riskroute.engine.tables.check_tables` refuses the compact tables: the error names the
    first bad (speed node, height node) and the descent inputs.

    Raises
    ------
    NonFiniteTablesError
    """
    row_speed = np.empty(tables.distance.shape[0])
    for k, row in enumerate(tables.speed_rows):
        if row >= 0:
            row_speed[row] = speed_nodes[k]
    for table in ("distance", "fall_time", "harm"):
        values = getattr(tables, table)
        if all_finite(values):
            continue
        bad = ~(np.abs(values) <= MAX_TABLE_VALUE)
        if table == "harm":
            bad = bad.any(axis=0)  # over the shelter nodes
        row, node = np.unravel_index(int(np.argmax(bad.any(axis=2))), bad.shape[:2])
        raise non_finite_tables_error(
            table, float(row_speed[row]), float(tables.heights[node]), setup
        )


@dataclass
class GroundStep:
    """Per-sample inputs of the ground step and the tables (built by :meth:`prepare`)."""

    terrain: TerrainRaster | None
    shelter: ShelterRaster | None
    tables: GroundTables
    k0: np.ndarray
    k1: np.ndarray
    wk: np.ndarray
    agl: np.ndarray
    elevation: np.ndarray
    terrain_min_m: float
    radius: np.ndarray
    dem_origin: np.ndarray | None = None
    dem_jacobian: np.ndarray | None = None
    shelter_origin: np.ndarray | None = None
    shelter_jacobian: np.ndarray | None = None
    #: the four row arrays every chunk writes into (made at the first chunk, for the largest)
    _buffers: tuple[np.ndarray, ...] = ()

    @classmethod
    def prepare(
        cls,
        *,
        samples: RouteSamples,
        terrain_elevation: np.ndarray | None,
        terrain: TerrainRaster | None,
        shelter: ShelterRaster | None,
        setup: DescentSetup,
        harm: HarmModel,
        draws: Draws,
        plan: NodePlan,
        wind_factor: np.ndarray,
    ) -> GroundStep:
        """Speed blends, heights of fall, tables and footprint radii of the samples.

        Raises
        ------
        InputError
            A sample at or below the terrain, or over terrain nodata.
        """
        speed_index, speed_weight = locate_on_nodes(samples.speed_mps, plan.speed_nodes)
        k0 = speed_index
        k1 = np.minimum(speed_index + 1, plan.speed_nodes.size - 1)
        k1 = np.where(speed_weight > 0.0, k1, k0)
        used = np.unique(np.concatenate([k0, k1]))
        agl = np.asarray(samples.altitude_m, dtype=np.float64)
        wind_speed = np.hypot(draws.wind_east, draws.wind_north)
        top_speed = int(used[-1])
        elevation = np.zeros_like(agl)
        terrain_min = 0.0
        dem_origin = dem_jac = None
        if terrain is not None:
            if terrain_elevation is None:
                terrain_elevation = terrain.elevation_at(samples.lon, samples.lat)
            ground = np.asarray(terrain_elevation, dtype=np.float64)
            elevation = ground + agl
            clearance = elevation - ground
            bad = ~(clearance > 0.0)
            if bad.any():
                i = int(np.argmax(bad))
                raise terrain_clearance_error(
                    terrain.path,
                    samples.distance_m[i],
                    samples.lon[i],
                    samples.lat[i],
                    float(clearance[i]),
                )
            dem_origin, dem_jac = terrain.local_frames(samples.lon, samples.lat)
            terrain_min = float(np.min(ground))
            vx_top = _horizontal_speeds(setup, draws, plan.speed_nodes[top_speed])
            c = _drag_factors(setup, draws)
            for _ in range(6):  # the lowest terrain within reach of the highest fall
                fall = float(np.max(elevation) - terrain_min)
                with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                    result = ballistic_descent(  # absurd inputs: refused just below
                        fall,
                        setup.aircraft.mass_kg,
                        c,
                        vx_top,
                        draws.vertical_speed,
                        g=setup.gravity_mps2,
                        model=setup.model,
                    )
                for table, values in (("distance", result.distance), ("fall_time", result.time)):
                    if not all_finite(values):  # before a NaN reach reaches the raster window
                        speed = float(plan.speed_nodes[top_speed])
                        raise non_finite_tables_error(table, speed, fall, setup)
                reach = float(np.max(result.distance + wind_speed * result.time))
                reach = reach * max(float(np.max(wind_factor)), 1.0) + 1.0
                box = _pixel_box(dem_origin, dem_jac, np.full(agl.size, reach))
                window = terrain.window_for_pixel_bounds(*box, pad=1)
                values = terrain.read_values(window)
                low = float(np.nanmin(values)) if np.isfinite(values).any() else terrain_min
                if low >= terrain_min:
                    break
                terrain_min = low
            top = float(np.max(elevation) - terrain_min)
            heights = _extended_heights(plan, agl, top)
        else:
            heights = plan.altitude_nodes
        if shelter is not None:
            nodes = shelter.interpolation_nodes(MAX_SHELTER_NODES)
            shelter_nodes = nodes if nodes.size else SHELTER_GRID.copy()
        else:
            fatality = harm.fatality
            shelter_nodes = np.array(
                [fatality.shelter if isinstance(fatality, DalamagkidisFatality) else 1.0]
            )
        tables = build_ground_tables(
            setup, harm, draws, plan.speed_nodes, used, heights, shelter_nodes
        )
        check_ground_tables(tables, plan.speed_nodes, setup)
        if terrain is not None:
            tables = tables.with_node_steps(wind_speed)
        fall_cap = (elevation - terrain_min) if terrain is not None else agl
        radius = tables.radii(tables.speed_rows[k0], tables.speed_rows[k1], fall_cap, wind_speed)
        radius = radius * np.maximum(wind_factor, 1.0) + 1.0
        step = cls(
            terrain=terrain,
            shelter=shelter,
            tables=tables,
            k0=np.ascontiguousarray(tables.speed_rows[k0]),
            k1=np.ascontiguousarray(tables.speed_rows[k1]),
            wk=np.ascontiguousarray(speed_weight, dtype=np.float64),
            agl=np.ascontiguousarray(agl),
            elevation=np.ascontiguousarray(elevation),
            terrain_min_m=terrain_min,
            radius=radius,
            dem_origin=dem_origin,
            dem_jacobian=None if dem_jac is None else np.ascontiguousarray(dem_jac),
        )
        if shelter is not None:
            origin, jac = shelter.local_frames(samples.lon, samples.lat)
            step.shelter_origin = np.asarray(origin, dtype=np.float64)
            step.shelter_jacobian = np.ascontiguousarray(jac, dtype=np.float64)
        return step

    def chunk_size(self, n_draws: int) -> int:
        """Samples per chunk so that the per-draw rows stay small."""
        return max(1, GROUND_CHUNK_ELEMENTS // max(n_draws, 1))

    def _outputs(self, n: int, n_draws: int) -> tuple[np.ndarray, ...]:
        """The kernel's four output arrays for n samples: views of the kept buffers (made, or
        made larger, on the first call that needs them)."""
        width = n_draws if self.terrain is not None else 1
        kept = self._buffers
        if not kept or kept[0].shape[0] < n or kept[0].shape[1] != n_draws:
            from riskroute.engine._ground_kernels import empty_rows  # numba: no huge pages

            rows = max(n, min(self.chunk_size(n_draws), self.agl.size))
            self._buffers = (
                empty_rows(rows, n_draws),
                empty_rows(rows, n_draws),
                empty_rows(rows, n_draws),
                empty_rows(rows, width),
            )
        return tuple(b[:n] for b in self._buffers)

    def rows(
        self,
        lo: int,
        hi: int,
        frames_course_east: np.ndarray,
        frames_course_north: np.ndarray,
        wind_factor: np.ndarray,
        draws: Draws,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per-draw distance, fall time, A_c·P_F and height of fall of samples [lo, hi), and the
        draws lost per sample to the terrain and to the shelter raster.

        The four rows are views of arrays this step keeps and the next call writes again: read
        them before asking for another range, and from one thread at a time (the route loop
        reads each chunk's rows in every pass before the next chunk, docs/model.md §12.5; each
        run has its own step). A run's chunks thus write into the same memory instead of
        touching fresh pages (docs/benchmarks.md, "the ground rows' memory").
        """
        sl = slice(lo, hi)
        empty1 = np.empty(0)
        empty_i = np.zeros((hi - lo, 2, 2))
        zeros = np.zeros(hi - lo)
        radius = self.radius[sl]
        dem = empty1
        dem_w = dem_h = 1
        dem_col = dem_row = zeros
        dem_jac = empty_i
        dem_max = zeros
        dem_slope = np.full(hi - lo, np.inf)
        skip_top = np.zeros(hi - lo, dtype=np.int64)
        if self.terrain is not None and self.dem_origin is not None:
            assert self.dem_jacobian is not None
            box = _pixel_box(self.dem_origin[sl], self.dem_jacobian[sl], radius)
            window = self.terrain.window_for_pixel_bounds(*box, pad=2)
            values = self.terrain.read_values(window)
            dem = np.ascontiguousarray(values.reshape(-1))
            dem_h, dem_w = values.shape
            dem_col = np.ascontiguousarray(self.dem_origin[sl, 0] - window.col_off)
            dem_row = np.ascontiguousarray(self.dem_origin[sl, 1] - window.row_off)
            dem_jac = self.dem_jacobian[sl]
            dem_max = _local_maxima(values, dem_col, dem_row, dem_jac, radius)
            dem_slope = _local_slopes(values, dem_col, dem_row, dem_jac, radius)
            fall_cap = self.elevation[sl] - self.terrain_min_m
            skip_top = np.searchsorted(self.tables.heights, fall_cap).astype(np.int64)
        sh = empty1
        sh_w = sh_h = 1
        sh_col = sh_row = zeros
        sh_jac = empty_i
        if self.shelter is not None and self.shelter_origin is not None:
            assert self.shelter_jacobian is not None
            box = _pixel_box(self.shelter_origin[sl], self.shelter_jacobian[sl], radius)
            window = self.shelter.window_for_pixel_bounds(*box, pad=1)
            values = self.shelter.read_values(window)
            if values.size == 0:
                values = np.full((1, 1), np.nan)
                window = Window(0, 0, 1, 1)
            sh = np.ascontiguousarray(values.reshape(-1))
            sh_h, sh_w = values.shape
            sh_col = np.ascontiguousarray(self.shelter_origin[sl, 0] - window.col_off)
            sh_row = np.ascontiguousarray(self.shelter_origin[sl, 1] - window.row_off)
            sh_jac = self.shelter_jacobian[sl]
        t = self.tables
        from riskroute.engine._ground_kernels import ground_rows  # numba: for terrain runs only

        return ground_rows(
            t.heights,
            t.distance,
            t.fall_time,
            t.harm,
            t.shelter_nodes,
            self.k0[sl],
            self.k1[sl],
            self.wk[sl],
            self.agl[sl],
            self.elevation[sl],
            np.ascontiguousarray(frames_course_east[sl]),
            np.ascontiguousarray(frames_course_north[sl]),
            np.ascontiguousarray(wind_factor[sl]),
            draws.wind_east,
            draws.wind_north,
            dem,
            dem_w,
            dem_h,
            dem_col,
            dem_row,
            np.ascontiguousarray(dem_jac),
            dem_max,
            dem_slope,
            skip_top,
            t.node_step,
            sh,
            sh_w,
            sh_h,
            sh_col,
            sh_row,
            np.ascontiguousarray(sh_jac),
            TERRAIN_TOLERANCE_M,
            *self._outputs(hi - lo, draws.n),
        )


def _local_maxima(
    values: np.ndarray, col: np.ndarray, row: np.ndarray, jacobian: np.ndarray, radius: np.ndarray
) -> np.ndarray:
    """Highest terrain within each sample's footprint box [m] (a lower bound of the height of
    fall for the march: no root below ``z − max``); +inf where the box holds no valid cell."""
    reach = np.abs(jacobian).sum(axis=2) * radius[:, None]
    height, width = values.shape
    c0 = np.clip(np.floor(col - reach[:, 0]).astype(np.int64) - 1, 0, width)
    c1 = np.clip(np.ceil(col + reach[:, 0]).astype(np.int64) + 2, 0, width)
    r0 = np.clip(np.floor(row - reach[:, 1]).astype(np.int64) - 1, 0, height)
    r1 = np.clip(np.ceil(row + reach[:, 1]).astype(np.int64) + 2, 0, height)
    out = np.full(col.size, np.inf)
    for i in range(col.size):
        box = values[r0[i] : r1[i], c0[i] : c1[i]]
        if box.size and np.isfinite(box).any():
            out[i] = float(np.nanmax(box))
    return out


def _local_slopes(
    values: np.ndarray, col: np.ndarray, row: np.ndarray, jacobian: np.ndarray, radius: np.ndarray
) -> np.ndarray:
    """Bound on how fast the bilinear terrain changes along the ground within each sample's
    footprint box [m per m]: ``Gc·(|J00| + |J01|) + Gr·(|J10| + |J11|)``, Gc and Gr the largest
    differences between neighbouring cells along a row and a column of the box [m per pixel].
    +inf where the box leaves the window or holds nodata (the march then visits every node)."""
    rows_px = np.abs(jacobian).sum(axis=2)
    reach = rows_px * radius[:, None]
    height, width = values.shape
    c0 = np.floor(col - reach[:, 0]).astype(np.int64) - 1
    c1 = np.ceil(col + reach[:, 0]).astype(np.int64) + 2
    r0 = np.floor(row - reach[:, 1]).astype(np.int64) - 1
    r1 = np.ceil(row + reach[:, 1]).astype(np.int64) + 2
    inside = (c0 >= 0) & (r0 >= 0) & (c1 <= width) & (r1 <= height)
    out = np.full(col.size, np.inf)
    for i in np.flatnonzero(inside):
        box = values[r0[i] : r1[i], c0[i] : c1[i]]
        if box.shape[0] < 2 or box.shape[1] < 2 or not np.isfinite(box).all():
            continue
        gc = float(np.max(np.abs(np.diff(box, axis=1))))
        gr = float(np.max(np.abs(np.diff(box, axis=0))))
        out[i] = gc * rows_px[i, 0] + gr * rows_px[i, 1]
    return out


def _pixel_box(
    origin: np.ndarray, jacobian: np.ndarray, radius: np.ndarray
) -> tuple[float, float, float, float]:
    reach = np.abs(jacobian).sum(axis=2) * radius[:, None]
    lo = (origin - reach).min(axis=0)
    hi = (origin + reach).max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def check_ground_losses(
    samples: RouteSamples,
    lost: np.ndarray,
    n_draws: int,
    file: object,
    what: str,
    max_fraction: float,
) -> None:
    """Refuse samples whose falls lose more than ``max_fraction`` of draws on a ground raster."""
    fraction = lost / max(n_draws, 1)
    if not (fraction > max_fraction).any():
        return
    i = int(np.argmax(fraction))
    raise InputError(
        f"the impact footprint of the route at {samples.distance_m[i]:.0f} m along it {what} "
        f"({100 * fraction[i]:.2f} % of impacts; at most {100 * max_fraction:g} % allowed); use "
        "a raster that covers the route and its impact footprint, without nodata there",
        file=str(file),
        where=format_lonlat(samples.lon[i], samples.lat[i]),
    )
