"""Where the aircraft comes down given an event: the impact-probability grid, in sparse tiles.

:class:`ImpactDensity` is what the engine returns; :class:`_ImpactTiles` accumulates it during
the run in ``IMPACT_TILE`` × ``IMPACT_TILE`` tiles of the raster grid, so that memory grows with
the route's footprint, not with its bounding box.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
from rasterio.windows import Window
from rasterio.windows import transform as window_transform

from riskroute.population import PopulationRaster

__all__ = ["IMPACT_TILE", "ImpactDensity"]

#: side of the sparse tiles of the impact-probability grid [cells]
IMPACT_TILE = 256


class ImpactDensity:
    """Where the aircraft comes down given an event during the flight, on the raster's grid.

    ``probability`` holds the time-weighted probability per cell of the window ``window`` of
    the population raster (it sums to the share of impacts that landed on valid cells).

    The engine stores it as sparse tiles of the raster grid (:meth:`iter_tiles`); the dense
    ``probability`` array of the whole ``window`` (the bounding box of the footprint) is
    assembled on first access. Writers of large routes should iterate :meth:`iter_tiles`.
    """

    def __init__(
        self,
        window: Window,
        probability: np.ndarray | None = None,
        crs: Any = None,
        transform: Any = None,
        *,
        tiles: dict[tuple[int, int], tuple[Window, np.ndarray]] | None = None,
    ):
        if probability is None and tiles is None:
            raise ValueError("ImpactDensity needs probability or tiles")
        self.window = window
        self.crs = crs
        self.transform = transform
        self._probability = probability
        self._tiles = tiles

    @property
    def probability(self) -> np.ndarray:
        if self._probability is None:
            col0, row0 = int(self.window.col_off), int(self.window.row_off)
            grid = np.zeros((int(self.window.height), int(self.window.width)))
            for window, values in self.iter_tiles():
                r, c = int(window.row_off) - row0, int(window.col_off) - col0
                grid[r : r + values.shape[0], c : c + values.shape[1]] = values
            self._probability = grid
        return self._probability

    @probability.setter
    def probability(self, values: np.ndarray) -> None:
        self._probability = values
        self._tiles = None

    def iter_tiles(self) -> Iterator[tuple[Window, np.ndarray]]:
        """Non-empty pieces as ``(window in raster pixels, probabilities)``, row-major order."""
        if self._tiles is None:
            yield self.window, self.probability
            return
        for key in sorted(self._tiles):
            yield self._tiles[key]

    def __repr__(self) -> str:
        n = "dense" if self._tiles is None else f"{len(self._tiles)} tiles"
        return f"ImpactDensity(window={self.window}, {n})"


class _ImpactTiles:
    """Sparse accumulator of the impact-probability grid in IMPACT_TILE × IMPACT_TILE tiles
    aligned to the raster grid; memory grows with the tiles the footprint touches."""

    def __init__(self, pop: PopulationRaster):
        self.pop = pop
        self.tiles: dict[tuple[int, int], tuple[Window, np.ndarray]] = {}
        self.bounds: list[int] | None = None  # col0, row0, col1, row1 of all windows added

    def add(self, window: Window, values: np.ndarray) -> None:
        col0, row0 = int(window.col_off), int(window.row_off)
        box = [col0, row0, col0 + int(window.width), row0 + int(window.height)]
        if self.bounds is None:
            self.bounds = box
        else:
            self.bounds = [
                min(self.bounds[0], box[0]),
                min(self.bounds[1], box[1]),
                max(self.bounds[2], box[2]),
                max(self.bounds[3], box[3]),
            ]
        rows, cols = np.nonzero(values)
        if rows.size == 0:
            return
        size = IMPACT_TILE
        for tr in range((row0 + rows.min()) // size, (row0 + rows.max()) // size + 1):
            for tc in range((col0 + cols.min()) // size, (col0 + cols.max()) // size + 1):
                r_a, r_b = (
                    max(tr * size, row0),
                    min((tr + 1) * size, row0 + values.shape[0], self.pop.height),
                )
                c_a, c_b = (
                    max(tc * size, col0),
                    min((tc + 1) * size, col0 + values.shape[1], self.pop.width),
                )
                if r_b <= r_a or c_b <= c_a:
                    continue
                piece = values[r_a - row0 : r_b - row0, c_a - col0 : c_b - col0]
                if not piece.any():
                    continue
                key = (tr, tc)
                if key not in self.tiles:
                    h = min(size, self.pop.height - tr * size)
                    w = min(size, self.pop.width - tc * size)
                    self.tiles[key] = (Window(tc * size, tr * size, w, h), np.zeros((h, w)))
                tile = self.tiles[key][1]
                tile[r_a - tr * size : r_b - tr * size, c_a - tc * size : c_b - tc * size] += piece

    @classmethod
    def join(cls, parts: list[_ImpactTiles]) -> _ImpactTiles:
        """The tiles of one pass over the samples of ``parts`` (passes over consecutive runs of
        samples on one grid, in route order): each cell the sum of the parts' cells in that
        order, as one pass would have added their chunks (bit for bit: a tile starts at +0)."""
        joined = cls(parts[0].pop)
        for part in parts:
            if part.bounds is None:
                continue
            if joined.bounds is None:
                joined.bounds = list(part.bounds)
            else:
                joined.bounds = [
                    min(joined.bounds[0], part.bounds[0]),
                    min(joined.bounds[1], part.bounds[1]),
                    max(joined.bounds[2], part.bounds[2]),
                    max(joined.bounds[3], part.bounds[3]),
                ]
            for key, (window, values) in part.tiles.items():
                if key in joined.tiles:
                    joined.tiles[key][1][...] += values
                else:
                    joined.tiles[key] = (window, values.copy())
        return joined

    def result(self) -> ImpactDensity | None:
        if self.bounds is None:
            return None
        col0, row0, col1, row1 = self.bounds
        window = Window(col0, row0, col1 - col0, row1 - row0)
        tiles = {}
        for key, (
            w,
            values,
        ) in self.tiles.items():  # crop the tiles to the footprint's bounding box
            c_a, r_a = max(int(w.col_off), col0), max(int(w.row_off), row0)
            c_b, r_b = min(int(w.col_off + w.width), col1), min(int(w.row_off + w.height), row1)
            piece = values[
                r_a - int(w.row_off) : r_b - int(w.row_off),
                c_a - int(w.col_off) : c_b - int(w.col_off),
            ]
            tiles[key] = (Window(c_a, r_a, c_b - c_a, r_b - r_a), piece)
        return ImpactDensity(
            window, None, self.pop.crs, window_transform(window, self.pop.transform), tiles=tiles
        )
