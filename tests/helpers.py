"""The one helpers module of the test suite: synthetic population rasters, route files and
configs in tmp_path, the bad-input catalogue's base config, the in-process CLI runner and ULog
files.

Import what you need (``from helpers import write_utm_raster, invoke``); test modules never import
each other.

Conventions: rasters are north-up GeoTIFFs, ``data[row, col]`` with row 0 at the north edge.
UTM rasters are centred on a whole-metre UTM point near the given lon/lat, so the raster's
geometric centre (``x0, y0`` in the returned :class:`UtmGrid`) is known exactly.
"""

from __future__ import annotations

import copy
import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyproj
import rasterio
import yaml
from affine import Affine
from click.testing import CliRunner, Result
from rasterio.transform import from_origin

from riskroute.cli import main

REPO = Path(__file__).resolve().parents[1]
NYC_LON, NYC_LAT = -73.95, 40.75
GEOD = pyproj.Geod(ellps="WGS84")


def utm_epsg(lon: float, lat: float) -> int:
    """EPSG code of the standard UTM zone of a point (computed here, not with riskroute)."""
    zone = int((lon + 180.0) // 6.0) + 1
    return (32600 if lat >= 0 else 32700) + zone


def write_raster(
    path: Path,
    data: np.ndarray,
    crs: Any,
    transform: Affine,
    *,
    nodata: float | None = None,
    dtype: str = "float32",
) -> Path:
    """Write a one-band GeoTIFF (``crs`` anything rasterio accepts, e.g. ``"EPSG:4326"``)."""
    path = Path(path)
    data = np.asarray(data)
    profile = dict(
        driver="GTiff",
        width=data.shape[1],
        height=data.shape[0],
        count=1,
        dtype=dtype,
        crs=crs,
        transform=transform,
    )
    if nodata is not None:
        profile["nodata"] = nodata
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(data.astype(dtype), 1)
    return path


@dataclass(frozen=True)
class UtmGrid:
    """Where a synthetic UTM raster lies: its CRS, transform and exact centre (x0, y0) [m]."""

    path: Path
    epsg: int
    transform: Affine
    x0: float
    y0: float
    cell_m: float
    shape: tuple[int, int]

    @property
    def to_lonlat(self) -> pyproj.Transformer:
        return pyproj.Transformer.from_crs(self.epsg, 4326, always_xy=True)

    def lonlat(
        self, x: Sequence[float] | float, y: Sequence[float] | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """UTM metres → lon/lat [deg]."""
        lon, lat = self.to_lonlat.transform(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return np.asarray(lon), np.asarray(lat)

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """UTM x, y of every cell centre, each of shape ``shape``."""
        rows, cols = np.indices(self.shape)
        x, y = self.transform @ (cols + 0.5, rows + 0.5)
        return np.asarray(x), np.asarray(y)


def write_utm_raster(
    path: Path,
    data: np.ndarray,
    *,
    cell_m: float,
    lon: float = NYC_LON,
    lat: float = NYC_LAT,
    nodata: float | None = None,
    dtype: str = "float32",
) -> UtmGrid:
    """A north-up UTM raster of ``data`` centred on the whole-metre UTM point nearest lon/lat."""
    epsg = utm_epsg(lon, lat)
    x0, y0 = pyproj.Transformer.from_crs(4326, epsg, always_xy=True).transform(lon, lat)
    x0, y0 = float(round(x0)), float(round(y0))
    height, width = np.shape(data)
    transform = from_origin(x0 - width * cell_m / 2.0, y0 + height * cell_m / 2.0, cell_m, cell_m)
    write_raster(path, data, f"EPSG:{epsg}", transform, nodata=nodata, dtype=dtype)
    return UtmGrid(Path(path), epsg, transform, x0, y0, float(cell_m), (int(height), int(width)))


def lonlat_transform(west: float, north: float, dlon: float, dlat: float) -> Affine:
    """North-up EPSG:4326 transform with cells of dlon × dlat degrees."""
    return from_origin(west, north, dlon, dlat)


def write_lonlat_raster(
    path: Path,
    data: np.ndarray,
    *,
    west: float,
    north: float,
    dlon: float,
    dlat: float,
    nodata: float | None = None,
    dtype: str = "float64",
) -> Affine:
    """A north-up EPSG:4326 raster; returns its transform."""
    transform = lonlat_transform(west, north, dlon, dlat)
    write_raster(path, data, "EPSG:4326", transform, nodata=nodata, dtype=dtype)
    return transform


def geod_cell_areas_m2(transform: Affine, height: int) -> np.ndarray:
    """True WGS84 area [m²] of the cells of each row of a north-up lon/lat grid, shape (height,).

    Independent of riskroute: ``pyproj.Geod.polygon_area_perimeter`` of each cell's outline,
    densified along its parallels (a geodesic between two corners is not a parallel).
    """
    west, dlon, north, dlat = transform.c, transform.a, transform.f, transform.e
    t = np.linspace(0.0, 1.0, 16)
    areas = np.empty(height)
    for r in range(height):
        top, bottom = north + r * dlat, north + (r + 1) * dlat
        lons = np.concatenate([west + dlon * t, west + dlon * t[::-1]])
        lats = np.concatenate([np.full(t.size, bottom), np.full(t.size, top)])
        area, _ = GEOD.polygon_area_perimeter(lons, lats)
        areas[r] = abs(area)
    return areas


def write_route_csv(
    path: Path,
    lon: Sequence[float],
    lat: Sequence[float],
    altitude_m: Sequence[float] | float,
    speed_mps: Sequence[float] | float,
) -> Path:
    """A CSV route ``lat,lon,altitude_m,speed_mps`` (the format of sample_routes/bronx.csv)."""
    lon, lat = np.atleast_1d(np.asarray(lon, float)), np.atleast_1d(np.asarray(lat, float))
    alt = np.broadcast_to(np.asarray(altitude_m, float), lon.shape)
    speed = np.broadcast_to(np.asarray(speed_mps, float), lon.shape)
    lines = ["lat,lon,altitude_m,speed_mps"]
    lines += [f"{b:.9f},{a:.9f},{h:g},{v:g}" for a, b, h, v in zip(lon, lat, alt, speed)]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return Path(path)


#: A complete schema-1 config (talon, no wind, JARUS + Dalamagkidis); paths are filled in.
BASE_CONFIG: dict[str, Any] = {
    "version": 1,
    "name": "synthetic test flight",
    "aircraft": {"preset": "talon"},
    "route": {"file": None, "sample_spacing_m": 10},
    "event": {
        "rate_per_flight_hour": 1.0e-3,
        "horizontal_speed_std_mps": 1.73,
        "vertical_speed_mps": {"mean": 0, "std": 2},
    },
    "descent": {"model": "paper", "gravity_mps2": 9.82, "air_density_kgm3": 1.3},
    "wind": {"model": "none"},
    "population": {"file": None, "units": "people_per_km2", "nodata": "error"},
    "harm": {
        "critical_area": {"model": "jarus"},
        "fatality": {"model": "dalamagkidis", "alpha_j": 1.0e5, "beta_j": 34, "shelter": 0.5},
    },
    "target": {"fatalities_per_flight_hour": 1.0e-6},
    "simulation": {"draws": 2000, "seed": 1},
    "output": {"dir": "out", "formats": ["json", "csv"]},
}


def _merge(base: dict, changes: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def write_config(path: Path, *, route: Path, population: Path, **sections: Any) -> Path:
    """Write a config YAML: :data:`BASE_CONFIG` with the route and population files (absolute
    paths) and ``sections`` deep-merged in, e.g. ``population={"units": "people_per_cell"}``."""
    document = _merge(
        BASE_CONFIG,
        {
            "route": {"file": str(Path(route).resolve())},
            "population": {"file": str(Path(population).resolve())},
        },
    )
    document = _merge(document, sections)
    Path(path).write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    return Path(path)


def copy_config(source: Path, destination: Path, **sections: Any) -> Path:
    """Copy a config to ``destination`` with its relative file paths made absolute (relative to
    the source's folder) and ``sections`` deep-merged in."""
    source = Path(source)
    document = yaml.safe_load(source.read_text(encoding="utf-8"))
    for section in ("route", "population", "wind"):
        value = document.get(section, {}).get("file")
        if value is not None and not Path(value).is_absolute():
            document[section]["file"] = str((source.parent / value).resolve())
    document = _merge(document, sections)
    Path(destination).write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    return Path(destination)


# ---------------------------------------------------------------- the bad-input catalogue's base
#: the valid starting config (the Brooklyn sample, files next to the config)
CATALOGUE_BASE: dict[str, Any] = {
    "version": 1,
    "name": "bad input catalogue",
    "aircraft": {"preset": "talon", "width_m": 1.718, "max_speed_mps": 30},
    "route": {"file": "route.geojson", "altitude_m": 80, "speed_mps": 12, "sample_spacing_m": 20},
    "event": {
        "rate_per_flight_hour": 1.0e-3,
        "horizontal_speed_std_mps": 1.73,
        "vertical_speed_mps": {"mean": 0, "std": 2},
    },
    "descent": {"model": "paper", "gravity_mps2": 9.82, "air_density_kgm3": 1.3},
    "wind": {"model": "observations", "file": "wind.csv"},
    "population": {"file": "population.tif", "units": "people_per_km2", "nodata": "error"},
    "harm": {
        "critical_area": {"model": "jarus"},
        "fatality": {"model": "dalamagkidis", "alpha_j": 1.0e5, "beta_j": 34, "shelter": 0.5},
    },
    "target": {"fatalities_per_flight_hour": 1.0e-6},
    "simulation": {"draws": 200, "seed": 1},
    "output": {"dir": "out", "formats": ["json", "csv"]},
}
DELETE = object()


def _merge_deleting(base: dict, changes: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if value is DELETE:
            out.pop(key, None)
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge_deleting(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def write_base(directory: Path) -> Path:
    """Copy the sample inputs into ``directory`` and write the valid config there."""
    shutil.copy(REPO / "sample_routes" / "brooklyn.geojson", directory / "route.geojson")
    for name in ("bronx.csv", "manhattan_park.kml", "queens_survey.plan", "staten_island.gpx"):
        shutil.copy(REPO / "sample_routes" / name, directory / ("route" + Path(name).suffix))
    shutil.copy(REPO / "data" / "nyc_population_100m.tif", directory / "population.tif")
    lines = (REPO / "data" / "wind_greensboro_tmy3.csv").read_text(encoding="utf-8").splitlines()
    (directory / "wind.csv").write_text("\n".join(lines[:300]) + "\n", encoding="utf-8")
    return write_catalogue_config(directory, {})


def write_catalogue_config(directory: Path, changes: dict) -> Path:
    """``directory/config.yaml``: the catalogue base, ``changes`` merged (``DELETE`` removes)."""
    path = directory / "config.yaml"
    path.write_text(
        yaml.safe_dump(_merge_deleting(CATALOGUE_BASE, changes), sort_keys=False), encoding="utf-8"
    )
    return path


# ---------------------------------------------------------------- running the CLI
def invoke(
    args: Sequence[Any], cwd: Path | None = None, *, catch_exceptions: bool = True
) -> Result:
    """``riskroute ARGS…`` in-process (from ``cwd`` when given); arguments are turned to strings."""
    old = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=catch_exceptions)
    finally:
        os.chdir(old)


def run_quick(config: Path, out: Path, formats: str, draws: int, *sets: str) -> Result:
    """``riskroute run CONFIG --out OUT --quiet`` with ``output.formats=[FORMATS]``, a few draws
    and more ``--set`` KEY=VALUE items (the outputs' tests, where the draws do not matter)."""
    args = ["run", config, "--out", out, "--quiet", "--set", f"output.formats=[{formats}]"]
    for item in (f"simulation.draws={draws}", *sets):
        args += ["--set", item]
    return invoke(args)


def subprocess_env() -> dict[str, str]:
    """The environment for ``python -m riskroute`` run from tmp_path: this checkout's package."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    return env


def assert_one_line_error(result, expect: tuple[str, ...]) -> str:
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    line = lines[0]
    assert line.startswith("riskroute: error: "), line
    for text in expect:
        assert text in line, f"{text!r} not in {line!r}"
    assert "np.float" not in line and "np.int" not in line, (
        line
    )  # numpy reprs leaking into messages
    return line


# ---------------------------------------------------------------- config files (tests/unit/config)
#: The example of the config contract, as users write it (comments, flow mappings, 1.0e5).
CONTRACT_YAML = """\
version: 1                          # required, must be 1
name: Brooklyn waterfront inspection
aircraft:
  mass_kg: 3.75                     # in [0.01, 1000]
  frontal_area_m2: 0.1
  width_m: 1.5
  max_speed_mps: 25
  drag_coefficient: {mean: 0.9, std: 0.447}
route:
  file: ../sample_routes/brooklyn.geojson
  format: auto
  altitude_m: 80
  speed_mps: 12
  sample_spacing_m: 10
  heights_above_ground: false
event:
  rate_per_flight_hour: 1.0e-3
  horizontal_speed_std_mps: 1.73
  vertical_speed_mps: {mean: 0, std: 2}
descent:
  model: paper
  gravity_mps2: 9.82
  air_density_kgm3: 1.3
wind:
  model: observations
  file: ../data/wind.csv
  speed_column: speed_mps
  direction_column: direction_deg
  height_correction: none
population:
  file: ../data/nyc_population_100m.tif
  units: people_per_km2
  nodata: error
  band: 1
harm:
  critical_area: {model: jarus}
  fatality: {model: dalamagkidis, alpha_j: 1.0e5, beta_j: 34, shelter: 0.5}
target:
  fatalities_per_flight_hour: 1.0e-6
simulation:
  draws: 10000
  seed: 1
output:
  dir: ../out/brooklyn
  formats: [json, csv, geojson, geotiff, kml]
"""
#: :data:`CONTRACT_YAML` as data (1.0e5 written so that PyYAML alone reads it as a number)
CONTRACT: dict[str, Any] = yaml.safe_load(CONTRACT_YAML.replace("1.0e5", "100000.0"))


def write_config_text(tmp_path: Path, text: str, name: str = "study.yaml") -> Path:
    """``tmp_path/configs/<name>`` with ``text``: relative paths in it point at ``tmp_path``."""
    folder = tmp_path / "configs"
    folder.mkdir(exist_ok=True)
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def with_value(data: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    """A deep copy of ``data`` with ``value`` set (or the key deleted, ``DELETE``) at ``dotted``."""
    data = copy.deepcopy(data)
    *parents, last = dotted.split(".")
    node = data
    for key in parents:
        node = node.setdefault(key, {})
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return data


def line_of(text: str, dotted: str) -> int:
    """1-based line of the key ``dotted`` in block-style YAML ``text`` (found by indentation)."""
    lines = text.splitlines()
    start, indent = 0, 0
    for key in dotted.split("."):
        for number in range(start, len(lines)):
            line = lines[number]
            if line.startswith(" " * indent + key + ":"):
                start, indent = number + 1, indent + 2
                break
            if line.strip() and len(line) - len(line.lstrip()) < indent:  # left the section
                raise AssertionError(f"{dotted} not in the text")
        else:
            raise AssertionError(f"{dotted} not in the text")
    return start


def config_error(path: Path, overrides: Sequence[str] = ()) -> Any:
    """The :class:`riskroute.errors.InputError` that loading ``path`` raises (fails if none)."""
    from riskroute.config import load_config
    from riskroute.errors import InputError

    try:
        load_config(path, overrides)
    except InputError as exc:
        return exc
    raise AssertionError(f"{path} loaded without an error")


# ---------------------------------------------------------------- inputs broken on purpose
def write_raster_elsewhere(directory: Path) -> None:
    """``population.tif``: a valid 2 km × 2 km raster in Queens, off the Brooklyn route."""
    write_utm_raster(
        directory / "population.tif",
        np.full((20, 20), 1000.0),
        cell_m=100.0,
        lon=-73.80,
        lat=40.75,
    )


def write_nodata_under_route(directory: Path) -> None:
    """``population.tif``: the NYC raster with its nodata value near a vertex of the Brooklyn
    route (lon -74.0003, lat 40.6958)."""
    with rasterio.open(REPO / "data" / "nyc_population_100m.tif") as src:
        data = src.read(1)
        profile = src.profile
        x, y = pyproj.Transformer.from_crs(4326, src.crs, always_xy=True).transform(
            -74.0003, 40.6958
        )
        row, col = src.index(x, y)
    data[row - 1 : row + 2, col - 1 : col + 2] = profile["nodata"]
    with rasterio.open(directory / "population.tif", "w", **profile) as dst:
        dst.write(data, 1)


# -- PX4 ULog files (route reader tests) ------------------------------------------------------


def ulog_bytes(topics: dict[str, tuple[list[tuple[str, str]], list[tuple]]]) -> bytes:
    """A minimal ULog file built to the PX4 "ULog File Format" description (docs.px4.io):
    the 16-byte header (magic ``ULog\\x01\\x12\\x35``, version 1, timestamp), a Flag Bits
    message, one Format message per topic, then an Add Logged message and the Data messages.

    ``topics``: name -> (``[(c_type, field), …]`` with ``("uint64_t", "timestamp")`` first,
    rows of values in that order).
    """
    import struct

    codes = {
        "uint64_t": "Q",
        "int64_t": "q",
        "double": "d",
        "float": "f",
        "int32_t": "i",
        "uint32_t": "I",
        "uint8_t": "B",
        "bool": "?",
    }

    def message(kind: bytes, payload: bytes) -> bytes:
        return struct.pack("<HB", len(payload), kind[0]) + payload

    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))
    out += message(b"B", bytes(16) + struct.pack("<QQQ", 0, 0, 0))
    for name, (fields, _) in topics.items():
        spec = "".join(f"{c_type} {field};" for c_type, field in fields)
        out += message(b"F", f"{name}:{spec}".encode())
    for msg_id, (name, (fields, rows)) in enumerate(topics.items()):
        out += message(b"A", struct.pack("<BH", 0, msg_id) + name.encode())
        layout = "<" + "".join(codes[c_type] for c_type, _ in fields)
        for row in rows:
            out += message(b"D", struct.pack("<H", msg_id) + struct.pack(layout, *row))
    return bytes(out)


POSITION_FIELDS = [
    ("uint64_t", "timestamp"),
    ("double", "lat"),
    ("double", "lon"),
    ("float", "alt"),
]


#: the hidden folder of an output folder that holds its runs, lock and pointer
#: (riskroute.outputs.switch.STORE)
OUTPUT_STORE = ".riskroute"


def listing(folder: Path) -> list[str]:
    """The sorted names in an output folder, without its hidden run store ``.riskroute``."""
    return sorted(p.name for p in Path(folder).iterdir() if p.name != OUTPUT_STORE)


def output_leftovers(folder: Path) -> list[str]:
    """What a run left in an output folder beyond its outputs: hidden entries other than the
    run store, and in the store more than one run folder or a half-made pointer."""
    folder = Path(folder)
    names = [p.name for p in folder.iterdir() if p.name.startswith(".") and p.name != OUTPUT_STORE]
    store = folder / OUTPUT_STORE
    if store.is_dir():
        runs = (
            sorted(p.name for p in (store / "runs").iterdir()) if (store / "runs").is_dir() else []
        )
        names += [f"{OUTPUT_STORE}/runs/{name}" for name in runs] if len(runs) > 1 else []
        names += [
            f"{OUTPUT_STORE}/{p.name}" for p in store.iterdir() if p.name.startswith("current-")
        ]
    return names


# ------------------------------------------------------------------ map figures
def _boxes_overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def map_furniture_problems(figure) -> list[str]:
    """What of a map figure's legend, scale bar and north arrow lies on the map's frame (where
    the data is), on each other or off the figure, one line per problem."""
    figure.canvas.draw()
    ax = figure.axes[0]
    frame = ax.get_window_extent()
    page = figure.bbox
    parts = [
        (t.get_text(), t.get_window_extent())
        for t in ax.texts
        if t.get_gid() in ("scale-label", "north-label")
    ]
    low, high = sorted(ax.get_xlim())
    parts += [  # the frame's own labels (those drawn): the furniture goes under them
        (f"tick label {label.get_text()}", label.get_window_extent())
        for tick, label in zip(ax.get_xticks(), ax.get_xticklabels())
        if label.get_visible() and label.get_text() and low <= tick <= high
    ]
    if ax.xaxis.label.get_text():
        parts.append(("x axis label", ax.xaxis.label.get_window_extent()))
    for legend in [ax.get_legend(), *figure.legends]:
        if legend is not None:
            parts.append(("legend", legend.get_window_extent()))
    problems = []
    if len([p for p in parts if p[0] in ("0", "N") or p[0].endswith((" m", " km"))]) < 3:
        problems.append("no scale bar labels or north arrow")
    for k, (name, box) in enumerate(parts):
        if _boxes_overlap(box, frame):
            problems.append(f"{name!r} lies on the map")
        if box.x0 < page.x0 - 0.5 or box.x1 > page.x1 + 0.5 or box.y0 < page.y0 - 0.5:
            problems.append(f"{name!r} leaves the figure")
        for other, other_box in parts[k + 1 :]:
            if _boxes_overlap(box, other_box):
                problems.append(f"{name!r} overlaps {other!r}")
    return problems


# ---------------------------------------------------------------- a tile server on 127.0.0.1
#: the colour of every tile the test server serves (RGB)
TILE_COLOUR = (40, 160, 90)


@dataclass
class TileServer:
    """An XYZ tile server on 127.0.0.1 in a thread (``with TileServer() as server:``).

    Serves a 256 × 256 PNG of :data:`TILE_COLOUR` for ``/{z}/{x}/{y}.png`` (or HTTP
    ``status`` for every request when given), and counts the requests.
    """

    status: int = 200
    requests: int = 0

    def __enter__(self) -> TileServer:
        import io
        import threading
        from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

        from PIL import Image

        buffer = io.BytesIO()
        Image.new("RGB", (256, 256), TILE_COLOUR).save(buffer, format="PNG")
        body, owner = buffer.getvalue(), self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                owner.requests += 1
                if owner.status != 200:
                    self.send_error(owner.status)
                    return
                self.send_response(200)
                self.send_header("Content-Type", "image/png")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *args: Any) -> None:
                pass

        self._server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        # a short poll: shutdown() waits for the loop's next look (0.5 s by default, per test)
        self._thread = threading.Thread(
            target=self._server.serve_forever, args=(0.02,), daemon=True
        )
        self._thread.start()
        return self

    @property
    def url(self) -> str:
        """The URL template of the tiles."""
        return f"http://127.0.0.1:{self._server.server_address[1]}/{{z}}/{{x}}/{{y}}.png"

    def __exit__(self, *exc: Any) -> None:
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)


# ---------------------------------------------------------------- files made by scripts/


def load_script(name: str) -> Any:
    """The module ``scripts/NAME.py`` (the scripts that make the test and sample files)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_day_night(folder: Path, *, lon: float = 4.35, lat: float = 50.85) -> tuple[Path, Path]:
    """``folder/day.tif`` and ``folder/night.tif``: ENACT-like grids (EPSG:3035, 1 km, people
    per cell) of ``scripts/make_day_night_grids.py`` around lon/lat (default Brussels)."""
    paths: tuple[Path, Path] = load_script("make_day_night_grids").write_day_night(
        folder, lon=lon, lat=lat
    )
    return paths


def write_osm_buildings(
    path: Path,
    buildings: Sequence[Sequence[tuple[float, float]]],
    *,
    courtyards: Sequence[tuple[Any, Any]] = (),
    timestamp: str | None = "2026-11-30T21:00:00Z",
    tag: str = "building",
    bbox: tuple[float, float, float, float] | None = None,
) -> Path:
    """An ``.osm.pbf`` of ``buildings`` (rings of (lon, lat), not closed) written by
    ``scripts/make_osm_buildings.py`` (pyosmium's SimpleWriter): closed ways tagged
    ``tag=yes``, each (outer, inner) of ``courtyards`` a multipolygon relation, the header's
    ``osmosis_replication_timestamp`` set to ``timestamp`` (None: left out), the header's
    bounding box to ``bbox``."""
    written: Path = load_script("make_osm_buildings").write_buildings_pbf(
        path, buildings, courtyards=courtyards, timestamp=timestamp, tag=tag, bbox=bbox
    )
    return written
