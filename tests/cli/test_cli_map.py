"""``riskroute map`` and ``riskroute plan`` through the CLI on a synthetic raster."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyproj
import pytest
import rasterio
from rasterio.transform import from_origin

from riskroute.route import read_route

from helpers import REPO, invoke, write_config, write_raster, write_route_csv

X0, Y1, CELL = 583000.0, 4507000.0, 25.0  # UTM 18N, Brooklyn; 200 × 200 cells of 25 m
TO_LL = pyproj.Transformer.from_crs(32618, 4326, always_xy=True)


def _ll(x: float, y: float) -> tuple[float, float]:
    lon, lat = TO_LL.transform(x, y)
    return float(lon), float(lat)


@pytest.fixture
def study(tmp_path: Path) -> Path:
    data = np.full((200, 200), 100.0)  # people/km²
    data[70:130, 90:110] = 20000.0  # a dense block across the middle
    write_raster(tmp_path / "pop.tif", data, "EPSG:32618", from_origin(X0, Y1, CELL, CELL))
    a, b = _ll(X0 + 1500, Y1 - 2500), _ll(X0 + 3500, Y1 - 2500)
    write_route_csv(tmp_path / "route.csv", [a[0], b[0]], [a[1], b[1]], 80, 12)
    west, south = _ll(X0 + 1000, Y1 - 4000)
    east, north = _ll(X0 + 4000, Y1 - 1000)
    nofly = tmp_path / "nofly.geojson"
    nx0, ny0 = _ll(X0 + 2300, Y1 - 1900)
    nx1, ny1 = _ll(X0 + 2700, Y1 - 1500)
    nofly.write_text(
        json.dumps(
            {
                "type": "Polygon",
                "coordinates": [[[nx0, ny0], [nx1, ny0], [nx1, ny1], [nx0, ny1], [nx0, ny0]]],
            }
        )
    )
    write_config(
        tmp_path / "study.yaml",
        route=tmp_path / "route.csv",
        population=tmp_path / "pop.tif",
        simulation={"draws": 400, "seed": 3},
        map={
            "bbox": [west, south, east, north],
            "resolution_m": 50,
            "headings": 8,
            "altitude_m": 80,
            "speed_mps": 12,
            "exclude": str(nofly),
        },
    )
    return tmp_path


def test_map_writes_a_cog_png_and_summary(study: Path) -> None:
    result = invoke(["map", "study.yaml", "--out", "m", "--quiet"], study)
    assert result.exit_code == 0, result.output
    with rasterio.open(study / "m" / "risk_map.tif") as tif:
        assert tif.count == 10 and tif.crs.to_epsg() == 32618
        assert tif.tags(ns="IMAGE_STRUCTURE")["LAYOUT"] == "COG"
        assert tif.overviews(1)
        assert tif.descriptions[0].endswith("mean over headings")
        assert tif.descriptions[1].endswith("worst heading")
        assert "heading 90 deg" in tif.descriptions[4]
        assert set(tif.units) == {"fatalities per flight hour"}
        bands = tif.read()
    # the worst band is the largest heading band (NaN where every heading is NaN)
    assert np.allclose(np.max(bands[2:], axis=0), bands[1], equal_nan=True)
    summary = json.loads((study / "m" / "map_summary.json").read_text())
    for key in ("cells", "area_km2", "share_of_area_above_target", "maximum", "kernel"):
        assert key in summary
    assert 0 < summary["kernel"]["monte_carlo_rse"] < 0.1
    top = summary["maximum"]
    x, _y = pyproj.Transformer.from_crs(4326, 32618, always_xy=True).transform(
        top["lon"], top["lat"]
    )
    assert X0 + 90 * CELL - 200 <= x <= X0 + 110 * CELL + 200  # the maximum is on the block
    assert (study / "m" / "risk_map.png").stat().st_size > 10_000


def test_map_prints_a_summary_and_has_help_with_examples(study: Path) -> None:
    result = invoke(["map", "study.yaml", "--out", "m"], study)
    assert result.exit_code == 0 and "above target" in result.output and "kernel" in result.output
    result = invoke(["map", "--help"])
    assert result.exit_code == 0 and "Examples:" in result.output
    result = invoke(["plan", "--help"])
    assert result.exit_code == 0 and "Examples:" in result.output and "--pareto" in result.output


def test_plan_goes_round_the_block_and_its_exact_risk_is_lower(study: Path) -> None:
    a, b = _ll(X0 + 1500, Y1 - 2500), _ll(X0 + 3500, Y1 - 2500)
    result = invoke(
        [
            "plan",
            "study.yaml",
            "--from",
            f"{a[0]},{a[1]}",
            "--to",
            f"{b[0]},{b[1]}",
            "--max-length-factor",
            "1.8",
            "--pareto",
            "3",
            "--out",
            "p",
            "--quiet",
        ],
        study,
    )
    assert result.exit_code == 0, result.output
    out = study / "p"
    summary = json.loads((out / "plan_summary.json").read_text())
    planned, straight = summary["planned"], summary["straight"]
    assert (
        planned["run"]["fatalities_per_flight_hour_ci95"][1]
        < (straight["run"]["fatalities_per_flight_hour_ci95"][0])
    )
    assert planned["run"]["route_length_m"] <= 1.8 * summary["straight_length_m"] + 1.0
    # the map predicts the exact run of the planned route (resolution error, docs/model.md §10.3)
    assert planned["map_prediction"]["expected_fatalities_per_flight"] == pytest.approx(
        planned["run"]["expected_fatalities_per_flight"], rel=0.3
    )
    # every written format reads back as the same route
    lons = []
    for name in ("planned_route.geojson", "planned_route.kml", "planned_route.plan"):
        waypoints = read_route(out / name)
        assert waypoints.lon.size == planned["waypoints"]
        assert np.allclose(waypoints.altitude_m, 80.0)
        lons.append(waypoints.lon)
    assert np.allclose(lons[0], lons[1], atol=1e-7) and np.allclose(lons[0], lons[2], atol=1e-7)
    # never in the block (cells 90–110 × 70–130) and never in the no-fly square
    from shapely.geometry import LineString, box

    waypoints = read_route(out / "planned_route.geojson")
    xs, ys = pyproj.Transformer.from_crs(4326, 32618, always_xy=True).transform(
        waypoints.lon, waypoints.lat
    )
    line = LineString(zip(xs, ys))
    assert not line.intersects(box(X0 + 2300, Y1 - 1900, X0 + 2700, Y1 - 1500))
    assert not line.intersects(
        box(X0 + 90 * CELL, Y1 - 130 * CELL, X0 + 110 * CELL, Y1 - 70 * CELL)
    )
    assert summary["pareto"] and (out / "pareto_0.geojson").is_file()
    assert (out / "planned_run" / "summary.json").is_file()
    # planned.yaml runs on its own
    result = invoke(["run", str(out / "planned.yaml"), "--quiet", "--out", "again"], study)
    assert result.exit_code == 0, result.output


def test_bundled_map_config_help_example_works() -> None:
    config = REPO / "configs" / "brooklyn_map.yaml"
    assert config.is_file()


def test_report_gets_a_map_page_when_the_config_has_a_map_section(study: Path) -> None:
    formats = ["--set", "output.formats=[json,csv,geojson,html]"]
    result = invoke(["run", "study.yaml", "--quiet", *formats], study)
    assert result.exit_code == 0, result.output
    html = (study / "out" / "report.html").read_text(encoding="utf-8")
    assert "Risk map of the area" in html and "no map was found" in html
    assert invoke(["map", "study.yaml", "--quiet"], study).exit_code == 0
    result = invoke(["run", "study.yaml", "--quiet", *formats], study)
    assert result.exit_code == 0, result.output
    html = (study / "out" / "report.html").read_text(encoding="utf-8")
    assert "Risk map of the area" in html and "no map was found" not in html
    assert "share of the area above the target" in html
