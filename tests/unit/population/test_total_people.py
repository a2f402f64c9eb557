"""The raster's total people of the summary (``population.raster_total_people``): the sum of
people per cell, summed once per file content and reading in a process."""

from __future__ import annotations

import numpy as np
import pytest

from riskroute.population import PopulationRaster, coverage

from helpers import write_utm_raster


def _open(path):
    return PopulationRaster.open(path, units="people_per_cell", nodata="zero", band=1)


def test_the_total_is_the_sum_of_the_cells_and_summed_once_per_content(tmp_path, monkeypatch):
    rng = np.random.default_rng(5)
    people = rng.integers(0, 50, (37, 41)).astype("float32")
    people[3, 4] = -9999.0  # nodata counts no one
    path = tmp_path / "p.tif"
    write_utm_raster(path, people, cell_m=100.0, nodata=-9999.0)
    expected = float(people[people >= 0].sum())
    with _open(path) as raster:
        assert coverage.total_people(raster, block=16) == pytest.approx(expected, rel=1e-12)
    # the same file again, in a new raster object: the sum is not read again
    with _open(path) as raster:
        monkeypatch.setattr(raster, "read_density", lambda *a: pytest.fail("read again"))
        assert coverage.total_people(raster) == pytest.approx(expected, rel=1e-12)
    monkeypatch.undo()
    # other content at the same path: summed anew
    people[0, 0] += 1000.0
    write_utm_raster(path, people, cell_m=100.0, nodata=-9999.0)
    with _open(path) as raster:
        assert coverage.total_people(raster) == pytest.approx(expected + 1000.0, rel=1e-12)
    # another reading of the same file (people per km² instead of per cell): summed anew
    with PopulationRaster.open(path, units="people_per_km2", nodata="zero", band=1) as raster:
        assert coverage.total_people(raster) == pytest.approx(
            (expected + 1000.0) * 0.01,
            rel=1e-3,  # a 100 m UTM cell is 0.01 km² to 1e-3
        )
