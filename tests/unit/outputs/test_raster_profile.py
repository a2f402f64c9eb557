"""The one GeoTIFF profile of every raster riskroute writes (riskroute.raster_profile)."""

from __future__ import annotations

import numpy as np
import rasterio
from affine import Affine

from riskroute.raster_profile import TILE, geotiff_profile

#: a 10 m UTM grid (the identity would make rasterio warn that nothing is georeferenced)
GRID = Affine(10.0, 0.0, 580_000.0, 0.0, -10.0, 4_500_000.0)


def test_tiled_only_when_a_tile_fits_each_way_and_options_pass_through(tmp_path):
    small = geotiff_profile(TILE - 1, 4 * TILE, 2, "float32", "EPSG:32618", GRID)
    assert "tiled" not in small and small["compress"] == "deflate" and small["predictor"] == 3
    big = geotiff_profile(TILE, TILE, 1, "float64", "EPSG:32618", GRID, zlevel=1)
    assert big["tiled"] and big["blockxsize"] == big["blockysize"] == TILE and big["zlevel"] == 1
    path = tmp_path / "a.tif"
    with rasterio.open(path, "w", **big, nodata=float("nan")) as dst:
        dst.write(np.arange(TILE * TILE, dtype=np.float64).reshape(TILE, TILE), 1)
    with rasterio.open(path) as src:
        assert src.block_shapes == [(TILE, TILE)] and src.compression.name == "deflate"
        assert src.read(1)[-1, -1] == TILE * TILE - 1 and src.transform == GRID


def test_the_spurious_reproject_warning_is_silenced_process_wide_and_only_it():
    """rasterio's "Dataset has no geotransform" warning of an in-memory reproject is ignored in
    every thread once an array reprojection ran (the web map's overlay), and any other
    NotGeoreferencedWarning still shows."""
    import threading
    import warnings

    from affine import Affine
    from rasterio.errors import NotGeoreferencedWarning

    from riskroute.outputs.web_map import _overlay

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        values = np.zeros((8, 8))
        values[3, 4] = 5.0
        overlay = _overlay(
            values, Affine(100.0, 0, 583_000.0, 0, -100.0, 4_507_000.0), "EPSG:32618", "viridis"
        )
        assert overlay is not None

        def warn(message):
            warnings.warn(message, NotGeoreferencedWarning, stacklevel=1)

        for message in ("Dataset has no geotransform, gcps, or rpcs.", "Another warning"):
            thread = threading.Thread(target=warn, args=(message,))
            thread.start()
            thread.join()
    assert [str(w.message) for w in seen if w.category is NotGeoreferencedWarning] == [
        "Another warning"
    ]
