"""impact_density.tif: where the impacts of an event during the flight fall, on the raster grid."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from riskroute.raster_profile import geotiff_profile

__all__ = ["write_impact_geotiff"]


def write_impact_geotiff(outcome, path: Path) -> None:
    """Write impact_density.tif on the population raster's grid.

    Band 1: probability that the impact of an event during the flight (time-weighted over the
    route) falls in the cell [-]; it sums to one minus the share of impacts off the raster.
    Band 2: the same as a density [1/km²], divided by each cell's true area.
    """
    import rasterio

    impact = outcome.result.impact_density
    if impact is None:
        raise ValueError("the run did not accumulate the impact density (geotiff not requested)")
    probability = impact.probability.astype(np.float32)
    area = outcome.cell_area_m2(impact.window)
    density = (impact.probability / area * 1e6).astype(np.float32)
    height, width = probability.shape
    profile = geotiff_profile(width, height, 2, "float32", impact.crs, impact.transform)
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(probability, 1)
        dst.write(density, 2)
        dst.set_band_description(1, "impact probability per cell given an event during the flight")
        dst.set_band_description(
            2, "impact probability density per km2 given an event during the flight"
        )
        dst.update_tags(
            riskroute_version=outcome.versions["riskroute"],
            name=outcome.name,
            config_sha256=outcome.config_sha256,
            draws=str(outcome.result.draws),
        )
