"""Descent and harm tables at (speed, altitude) nodes: the engine's one call to the physics.

The descent is evaluated once per (speed node, altitude node, draw) and interpolated bilinearly
per draw between nodes (docs/model.md §2–§4). Nodes: the distinct route speeds and altitudes
when there are few; otherwise a grid at about ``SPEED_NODE_STEP_MPS`` / ``ALTITUDE_NODE_STEP_M``
joined with the values many samples share (cruise legs), so that those samples sit exactly on a
node. Only the nodes some sample uses are tabulated (:class:`CompactTables`), one row of N draws
each, on a few threads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from riskroute.aircraft import AircraftSpec
from riskroute.descent.ballistic import ballistic_descent, drag_factor
from riskroute.descent.inputs import DescentInputSampler
from riskroute.distributions import Normal
from riskroute.engine.draws import Draws
from riskroute.harm import HarmModel

__all__ = [
    "ALTITUDE_NODE_STEP_M",
    "MAX_ALTITUDE_NODES",
    "MAX_SPEED_NODES",
    "MAX_TABLE_VALUE",
    "SPEED_NODE_STEP_MPS",
    "CompactTables",
    "DescentSetup",
    "NodePlan",
    "NonFiniteTablesError",
    "all_finite",
    "build_compact_tables",
    "check_tables",
    "interpolation_nodes",
    "locate_on_nodes",
    "non_finite_tables_error",
    "plan_nodes",
    "sample_nodes",
]

#: most altitude / speed nodes of the descent tables
MAX_ALTITUDE_NODES = 65
MAX_SPEED_NODES = 33
#: spacing of the interpolation nodes where samples vary continuously (ramps between waypoints)
#: [m] and [m/s]; the interpolation error this leaves is ~1e-4 of the result, far below the
#: Monte Carlo error (tests/unit/engine/test_engine_accuracy.py, docs/benchmarks.md)
ALTITUDE_NODE_STEP_M = 6.25
SPEED_NODE_STEP_MPS = 0.5
#: a value held by at least this share of the samples (a cruise altitude or speed) becomes a
#: node itself, so those samples read their table row without interpolation
FREQUENT_VALUE_SHARE = 0.01
#: altitude nodes per table-building task (one numpy call per task, tasks run on threads)
_TABLE_TASK_ROWS = 8
#: largest magnitude of a table entry: the tables are float32 (max 3.4e38); beyond, it overflowed
MAX_TABLE_VALUE = 3e38


class NonFiniteTablesError(ValueError):
    """The descent or harm tables hold NaN, inf, or values beyond float32 (absurd inputs).

    Attributes
    ----------
    table : str
        ``"distance"`` or ``"fall_time"`` (the descent inputs are at fault) or ``"harm"`` (the
        harm model's critical area or fatality probability, or the descent's impact speed,
        overflow).
    quantity : str
        What is not finite, in words (``"impact distance"``, ``"fall time"``,
        ``"expected casualty area A_c·P_F"``).
    speed_mps, altitude_m : float
        The first bad node: route speed [m/s] and altitude [m].
    inputs : dict of str to str
        The descent inputs by their argument names (``mass_kg``, ``frontal_area_m2``,
        ``drag_coefficient``, ``horizontal_speed_std_mps``, ``vertical_speed``,
        ``gravity_mps2``, ``air_density_kgm3``, ``model``), as text.
    """

    def __init__(
        self,
        message: str,
        table: str,
        *,
        quantity: str = "",
        speed_mps: float = math.nan,
        altitude_m: float = math.nan,
        inputs: dict[str, str] | None = None,
    ):
        super().__init__(message)
        self.table = table
        self.quantity = quantity
        self.speed_mps = speed_mps
        self.altitude_m = altitude_m
        self.inputs = dict(inputs or {})


@dataclass(frozen=True)
class DescentSetup:
    """The uncertain descent of one aircraft (docs/model.md §2).

    Parameters
    ----------
    aircraft : AircraftSpec
        Mass, frontal area, width and drag-coefficient distribution.
    horizontal_speed_std_mps : float
        Standard deviation of the initial horizontal speed [m/s]; its mean is the route speed
        at the sample. Truncated to vx > 0.
    vertical_speed : Normal
        Initial vertical speed [m/s], positive downwards.
    model : {"paper", "ode"}
        Descent model.
    gravity_mps2, air_density_kgm3 : float
        g [m/s²] and ρ_air [kg/m³].
    """

    aircraft: AircraftSpec
    horizontal_speed_std_mps: float
    vertical_speed: Normal
    model: Literal["paper", "ode"] = "paper"
    gravity_mps2: float = 9.82
    air_density_kgm3: float = 1.3

    @property
    def inputs(self) -> DescentInputSampler:
        """The one sampler of (C_D, vx, vy) of this setup (``riskroute.descent.inputs``).

        Its horizontal speed has mean ``aircraft.horizontal_speed.mean`` and the setup's std; the
        engine replaces the mean by the route speed at each speed node.
        """
        return DescentInputSampler(
            drag_coefficient=self.aircraft.drag_coefficient,
            horizontal_speed=Normal(
                self.aircraft.horizontal_speed.mean, self.horizontal_speed_std_mps
            ),
            vertical_speed=self.vertical_speed,
        )


@dataclass(frozen=True)
class CompactTables:
    """Descent outputs for the (speed node, altitude node) pairs that samples use.

    Row r of ``distance``, ``fall_time`` and ``harm`` (float32, shape (M, N)) is node
    ``(speed_nodes[node_speed[r]], altitude_nodes[node_altitude[r]])``: the descent and harm of
    every draw at that route speed and altitude.
    """

    speed_nodes: np.ndarray
    altitude_nodes: np.ndarray
    node_speed: np.ndarray
    node_altitude: np.ndarray
    distance: np.ndarray
    fall_time: np.ndarray
    harm: np.ndarray

    def footprint_radius(self, wind_speed: np.ndarray) -> np.ndarray:
        """Largest distance of an impact from its sample at each row [m], shape (M,)."""
        out = np.empty(self.distance.shape[0])
        for r in range(out.size):
            out[r] = float(np.max(self.distance[r] + wind_speed * self.fall_time[r]))
        return out


def interpolation_nodes(values: np.ndarray, step: float, max_nodes: int) -> np.ndarray:
    """Interpolation nodes for ``values``.

    The distinct values when there are at most ``max_nodes``; otherwise a grid over their range
    at about ``step`` (at most ``max_nodes`` points) joined with the values that many samples
    share (cruise legs), so that those samples sit exactly on a node.
    """
    distinct, counts = np.unique(np.round(values, 9), return_counts=True)
    if distinct.size <= max_nodes:
        return distinct
    n_grid = int(np.clip(np.ceil((distinct[-1] - distinct[0]) / step) + 1, 2, max_nodes))
    grid = np.linspace(distinct[0], distinct[-1], n_grid)
    is_frequent = counts >= max(3.0, FREQUENT_VALUE_SHARE * values.size)
    frequent = distinct[is_frequent][np.argsort(-counts[is_frequent], kind="stable")][:max_nodes]
    return np.unique(np.round(np.concatenate([grid, frequent]), 9))


def locate_on_nodes(values: np.ndarray, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower node index and upper-node weight of each value (weight 0 on a node)."""
    values = np.round(values, 9)
    if nodes.size == 1:
        return np.zeros(values.shape, dtype=np.int64), np.zeros(values.shape)
    index = np.clip(np.searchsorted(nodes, values, side="right") - 1, 0, nodes.size - 2)
    weight = (values - nodes[index]) / (nodes[index + 1] - nodes[index])
    weight = np.clip(weight, 0.0, 1.0)
    on_upper = weight >= 1.0
    index = np.where(on_upper, index + 1, index)
    weight = np.where(on_upper, 0.0, weight)
    weight[np.isclose(weight, 0.0, atol=1e-12)] = 0.0
    return index.astype(np.int64), weight


def sample_nodes(
    speed_index: np.ndarray,
    speed_weight: np.ndarray,
    altitude_index: np.ndarray,
    altitude_weight: np.ndarray,
    n_speeds: int,
    n_altitudes: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The table rows each sample needs and their bilinear weights.

    Returns ``(node_rows (n, 4), node_weights (n, 4), node_speed (M,), node_altitude (M,))``:
    corners (k0, l0), (k0, l1), (k1, l0), (k1, l1). A corner of weight 0 is not tabulated and
    points at the sample's (k0, l0) row (weight 0 × a finite value adds exactly 0).
    """
    k0 = speed_index
    l0 = altitude_index
    k1 = np.minimum(k0 + 1, n_speeds - 1)
    l1 = np.minimum(l0 + 1, n_altitudes - 1)
    wk, wl = speed_weight, altitude_weight
    weights = np.stack([(1.0 - wk) * (1.0 - wl), (1.0 - wk) * wl, wk * (1.0 - wl), wk * wl], axis=1)
    keys = np.stack(
        [
            k0 * n_altitudes + l0,
            k0 * n_altitudes + l1,
            k1 * n_altitudes + l0,
            k1 * n_altitudes + l1,
        ],
        axis=1,
    )
    keys = np.where(weights > 0.0, keys, keys[:, :1])
    used, rows = np.unique(keys, return_inverse=True)
    rows = rows.reshape(keys.shape).astype(np.int64)
    return (
        rows,
        np.ascontiguousarray(weights),
        (used // n_altitudes).astype(np.int64),
        (used % n_altitudes).astype(np.int64),
    )


@dataclass(frozen=True)
class NodePlan:
    """The table nodes and where each sample sits among them (:func:`plan_nodes`)."""

    speed_nodes: np.ndarray
    altitude_nodes: np.ndarray
    node_rows: np.ndarray  # (n, 4) table rows of each sample's corners
    node_weights: np.ndarray  # (n, 4) their bilinear weights
    node_speed: np.ndarray  # (M,) speed node of each table row
    node_altitude: np.ndarray  # (M,) altitude node of each table row


def plan_nodes(speed_mps: np.ndarray, altitude_m: np.ndarray, dt_s: np.ndarray) -> NodePlan:
    """Interpolation nodes from the samples that carry time, and each sample's corners.

    Parameters
    ----------
    speed_mps, altitude_m, dt_s : ndarray, shape (n,)
        Route speed [m/s], altitude [m] and time [s] of each sample.
    """
    n_samples = speed_mps.size
    # A zero-length sample changes nothing: it does not shape the nodes.
    timed = dt_s > 0 if np.any(dt_s > 0) else np.ones(n_samples, dtype=bool)
    speed_nodes = interpolation_nodes(speed_mps[timed], SPEED_NODE_STEP_MPS, MAX_SPEED_NODES)
    altitude_nodes = interpolation_nodes(
        altitude_m[timed], ALTITUDE_NODE_STEP_M, MAX_ALTITUDE_NODES
    )
    speed_index, speed_weight = locate_on_nodes(speed_mps, speed_nodes)
    altitude_index, altitude_weight = locate_on_nodes(altitude_m, altitude_nodes)
    node_rows, node_weights, node_speed, node_altitude = sample_nodes(
        speed_index,
        speed_weight,
        altitude_index,
        altitude_weight,
        speed_nodes.size,
        altitude_nodes.size,
    )
    return NodePlan(speed_nodes, altitude_nodes, node_rows, node_weights, node_speed, node_altitude)


def _drag_factors(setup: DescentSetup, draws: Draws) -> np.ndarray:
    """c = ½ ρ A C_D of every draw [kg/m], C_D truncated to > 0."""
    cd = setup.inputs.drag_coefficients(draws.u_drag)
    return drag_factor(setup.aircraft.frontal_area_m2, cd, setup.air_density_kgm3)


def _horizontal_speeds(setup: DescentSetup, draws: Draws, speed: float) -> np.ndarray:
    """Initial horizontal speeds of the draws around the route speed ``speed`` [m/s], vx > 0."""
    return setup.inputs.horizontal_speeds(draws.u_horizontal, mean=float(speed))


def _descend(
    setup: DescentSetup,
    harm: HarmModel,
    altitudes: np.ndarray,
    c: np.ndarray,
    vx: np.ndarray,
    vy: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Impact distance [m], fall time [s] and A_c·P_F [m²], shape (altitudes, draws)."""
    aircraft = setup.aircraft
    result = ballistic_descent(
        altitudes[:, None],
        aircraft.mass_kg,
        c[None, :],
        vx[None, :],
        vy[None, :],
        g=setup.gravity_mps2,
        model=setup.model,
    )
    area = harm.expected_casualty_area(
        result.impact_speed, result.impact_angle, mass_kg=aircraft.mass_kg, width_m=aircraft.width_m
    )
    return result.distance, result.time, area


def build_compact_tables(
    setup: DescentSetup,
    harm: HarmModel,
    draws: Draws,
    speed_nodes: np.ndarray,
    altitude_nodes: np.ndarray,
    node_speed: np.ndarray,
    node_altitude: np.ndarray,
    threads: int = 1,
) -> CompactTables:
    """Evaluate the descent and harm at the listed nodes for every draw, on ``threads`` threads.

    Row r holds node ``(speed_nodes[node_speed[r]], altitude_nodes[node_altitude[r]])``. Numpy
    ufuncs release the GIL; the split into tasks does not change any value.
    """
    c = _drag_factors(setup, draws)
    m = node_speed.size
    shape = (m, draws.n)
    distance = np.empty(shape, dtype=np.float32)
    fall_time = np.empty(shape, dtype=np.float32)
    harm_area = np.empty(shape, dtype=np.float32)
    order = np.lexsort((node_altitude, node_speed))
    tasks: list[tuple[int, np.ndarray]] = []
    for k in np.unique(node_speed):
        rows = order[node_speed[order] == k]
        for start in range(0, rows.size, _TABLE_TASK_ROWS):
            tasks.append((int(k), rows[start : start + _TABLE_TASK_ROWS]))
    vx_cache: dict[int, np.ndarray] = {}

    def horizontal(k: int) -> np.ndarray:
        if k not in vx_cache:
            vx_cache[k] = _horizontal_speeds(setup, draws, speed_nodes[k])
        return vx_cache[k]

    for k in np.unique(node_speed):  # the ppf is cheap; computing it once keeps the tasks pure
        horizontal(int(k))

    def tabulate(task: tuple[int, np.ndarray]) -> None:
        k, rows = task
        distance[rows], fall_time[rows], harm_area[rows] = _descend(
            setup, harm, altitude_nodes[node_altitude[rows]], c, vx_cache[k], draws.vertical_speed
        )

    def run(task: tuple[int, np.ndarray]) -> None:
        # absurd inputs overflow here (and in the cast to float32): check_tables says so in
        # one error instead of numpy warnings from every thread
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            tabulate(task)

    if threads > 1 and len(tasks) > 1:
        from concurrent.futures import ThreadPoolExecutor  # on use (≈ 0.01–0.02 s)

        with ThreadPoolExecutor(max_workers=threads) as pool:
            list(pool.map(run, tasks))
    else:
        for task in tasks:
            run(task)
    return CompactTables(
        speed_nodes, altitude_nodes, node_speed, node_altitude, distance, fall_time, harm_area
    )


#: the tables a descent's numbers are in, and what each holds (for the error)
_TABLE_QUANTITIES = (
    ("distance", "impact distance"),
    ("fall_time", "fall time"),
    ("harm", "expected casualty area A_c·P_F"),
)


def all_finite(values: np.ndarray) -> bool:
    """No NaN, inf or float32-overflowing entry in ``values`` (max and min propagate NaN: one
    pass each, no temporary, for the usual all-good tables)."""
    return values.size == 0 or bool(
        values.max() <= MAX_TABLE_VALUE and values.min() >= -MAX_TABLE_VALUE
    )


def check_tables(tables: CompactTables, setup: DescentSetup) -> None:
    """Refuse tables with NaN, inf or float32-overflowing entries, naming the descent inputs.

    Without this, NaN impact points land nowhere and are counted as impacts off the raster
    (blaming the population file), and an infinite harm gives an infinite risk.

    Raises
    ------
    NonFiniteTablesError
        A ``ValueError`` naming the table, its first bad node and the descent inputs.
    """
    for table, _ in _TABLE_QUANTITIES:
        values = getattr(tables, table)
        if all_finite(values):
            continue
        row = int(np.argmax((~(np.abs(values) <= MAX_TABLE_VALUE)).any(axis=1)))
        speed = float(tables.speed_nodes[tables.node_speed[row]])
        altitude = float(tables.altitude_nodes[tables.node_altitude[row]])
        raise non_finite_tables_error(table, speed, altitude, setup)


def non_finite_tables_error(
    table: str, speed: float, altitude: float, setup: DescentSetup
) -> NonFiniteTablesError:
    """The error for ``table`` (``"distance"``, ``"fall_time"`` or ``"harm"``) not finite at the
    node of route speed ``speed`` [m/s] and altitude ``altitude`` [m]: the descent inputs
    listed (the harm model named too for ``"harm"``)."""
    what = dict(_TABLE_QUANTITIES)[table]
    aircraft = setup.aircraft
    cd, vy = aircraft.drag_coefficient, setup.vertical_speed
    inputs = {
        "mass_kg": f"{aircraft.mass_kg:g}",
        "frontal_area_m2": f"{aircraft.frontal_area_m2:g}",
        "drag_coefficient": f"N({cd.mean:g}, {cd.std:g}²)",
        "horizontal_speed_std_mps": f"{setup.horizontal_speed_std_mps:g}",
        "vertical_speed": f"N({vy.mean:g}, {vy.std:g}²)",
        "gravity_mps2": f"{setup.gravity_mps2:g}",
        "air_density_kgm3": f"{setup.air_density_kgm3:g}",
        "model": setup.model,
    }
    listed = ", ".join(f"{name} {value}" for name, value in inputs.items())
    cause = (
        "the harm model (critical area, fatality probability) or these descent inputs"
        if table == "harm"
        else "these descent inputs"
    )
    return NonFiniteTablesError(
        f"the {what} is not a finite number (NaN, inf or above {MAX_TABLE_VALUE:g}) at speed "
        f"{speed:g} m/s, altitude {altitude:g} m: {cause} are far outside the range the model "
        f"covers ({listed})",
        table,
        quantity=what,
        speed_mps=speed,
        altitude_m=altitude,
        inputs=inputs,
    )
