"""Hostile and careless inputs (issue 23): nothing overwritten, nothing leaked, nothing hangs.

One test (or a few) per defect of the issue, numbered as there:

1-4   data loss: outputs replacing inputs, named files of others, two runs into one folder, a
      kill during the switch of the outputs;
5-9   secrets and reach: file content in messages, GDAL's network, ``--inputs-under``, control
      characters, fleet route names;
10-17 crashes and hangs: device files and FIFOs, KMZ bombs, deep JSON, huge rasters and
      routes, control characters in ``--set``, looping ULogs, unreachable schedulers, tiny
      spacings and full disks.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from riskroute.errors import ParameterError
from riskroute.outputs.staging import move_into_place, staging_folder
from riskroute.outputs.switch import STEPS, folder_lock

from helpers import (
    REPO,
    assert_one_line_error,
    invoke,
    listing,
    output_leftovers,
    subprocess_env,
    write_base,
    write_catalogue_config,
)

DRAWS = ["--set", "simulation.draws=200"]


@pytest.fixture
def base_dir(tmp_path: Path) -> Path:
    write_base(tmp_path)
    return tmp_path


def riskroute(args: list[str], cwd: Path, *, env: dict[str, str] | None = None, timeout=120):
    """``python -m riskroute ARGS`` as a real process."""
    return subprocess.run(
        [sys.executable, "-m", "riskroute", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env or subprocess_env(),
    )


# ------------------------------------------------------------------ 1. outputs replacing inputs
def test_01_run_refuses_an_output_that_would_replace_its_input(base_dir: Path) -> None:
    """The output folder is the input folder: route.geojson would be replaced."""
    write_catalogue_config(base_dir, {"output": {"dir": ".", "formats": ["json", "geojson"]}})
    before = (base_dir / "route.geojson").read_bytes()
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    line = assert_one_line_error(
        result, ("config.yaml", "output.dir", "route.geojson", "route.file")
    )
    assert "would replace the input" in line
    assert (base_dir / "route.geojson").read_bytes() == before
    assert not (base_dir / "summary.json").exists()  # refused before computing


def test_01_symlinks_and_hard_links_are_the_same_file(base_dir: Path) -> None:
    (base_dir / "out").mkdir()
    os.link(base_dir / "wind.csv", base_dir / "out" / "samples.csv")  # the wind file, hard-linked
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert_one_line_error(result, ("output.dir", "samples.csv", "wind.file"))
    (base_dir / "out" / "samples.csv").unlink()
    (base_dir / "out" / "summary.json").symlink_to(base_dir / "population.tif")
    result = invoke(["run", "config.yaml", "-q", *DRAWS, "--out", "out"], base_dir)
    assert_one_line_error(result, ("--out", "summary.json", "population.file"))


def test_01_check_write_outputs_refuses_too(base_dir: Path) -> None:
    changes = {"route": {"file": "route.kml"}, "output": {"dir": ".", "formats": ["kml"]}}
    write_catalogue_config(base_dir, changes)
    result = invoke(["check", "config.yaml", "--write-outputs", *DRAWS], base_dir)
    assert result.exit_code == 2
    assert "would replace the input route.file" in result.output


# ------------------------------------------------------------------ 2. named output files
def test_02_check_output_never_replaces_its_config(base_dir: Path) -> None:
    before = (base_dir / "config.yaml").read_bytes()
    for extra in ([], ["--force"]):
        result = invoke(
            ["check", "config.yaml", "--validate-only", "--output", "config.yaml", *extra],
            base_dir,
        )
        assert_one_line_error(result, ("config.yaml", "--output", "input CONFIG"))
    assert (base_dir / "config.yaml").read_bytes() == before


def test_02_check_output_refuses_a_foreign_file_unless_forced(base_dir: Path) -> None:
    notes = base_dir / "notes.txt"
    notes.write_text("my notes\n")
    args = ["check", "config.yaml", "--validate-only", "--format", "junit", "--output", "notes.txt"]
    result = invoke(args, base_dir)
    assert_one_line_error(result, ("notes.txt", "--output", "--force"))
    assert notes.read_text() == "my notes\n"
    # its own earlier report is replaced without --force, in every format
    for fmt in ("junit", "json", "text"):
        args = ["check", "config.yaml", "--validate-only", "--format", fmt, "--output", "r.out"]
        assert invoke(args, base_dir).exit_code == 0
        assert invoke(args, base_dir).exit_code == 0, fmt
    result = invoke([*args[:-1], "notes.txt", "--force"], base_dir)
    assert result.exit_code == 0, result.output
    assert "config(s)" in notes.read_text()


def test_02_descent_plot_refuses_a_foreign_file_unless_forced(tmp_path: Path) -> None:
    photo = tmp_path / "photo.png"
    photo.write_bytes(b"\x89PNG\r\n\x1a\n not mine")
    args = ["descent", "--aircraft", "talon", "--altitude", "50", "--draws", "200"]
    result = invoke([*args, "--plot", "photo.png"], tmp_path)
    assert_one_line_error(result, ("photo.png", "--plot", "--force"))
    assert photo.read_bytes() == b"\x89PNG\r\n\x1a\n not mine"
    assert invoke([*args, "--plot", "mine.png"], tmp_path).exit_code == 0
    assert invoke([*args, "--plot", "mine.png"], tmp_path).exit_code == 0  # its own: replaced
    assert invoke([*args, "--plot", "photo.png", "--force"], tmp_path).exit_code == 0


# ------------------------------------------------------------------ 3. one writer per folder
def test_03_a_second_writer_waits_for_the_lock_and_says_so_when_it_gives_up(
    tmp_path: Path,
) -> None:
    with (
        folder_lock(tmp_path),
        pytest.raises(ParameterError, match="another riskroute run is writing into"),
        folder_lock(tmp_path, wait_s=0.2),
    ):
        pass
    with folder_lock(tmp_path, wait_s=0.2):  # released: free again
        pass


def test_03_a_switch_waits_while_another_holds_the_folder(tmp_path: Path, capfd) -> None:
    out = tmp_path / "out"
    done = threading.Event()

    def write() -> None:
        with staging_folder(out) as staging:
            (staging / "a.txt").write_text("second")
            move_into_place([staging / "a.txt"], out)
        done.set()

    with folder_lock(out):
        thread = threading.Thread(target=write)
        thread.start()
        assert not done.wait(0.5)  # waiting for the lock
    thread.join(10)
    assert done.is_set() and (out / "a.txt").read_text() == "second"
    assert "waiting for another riskroute run" in capfd.readouterr().err


def test_03_two_runs_into_one_folder_leave_one_complete_run(base_dir: Path) -> None:
    """Two real runs at once with different sample spacings: every file is of one run."""
    write_catalogue_config(base_dir, {"output": {"formats": ["json", "csv", "geotiff"]}})
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "riskroute",
                "run",
                "config.yaml",
                "-q",
                *DRAWS,
                "--set",
                f"route.sample_spacing_m={spacing}",
            ],
            cwd=base_dir,
            env=subprocess_env(),
            stderr=subprocess.PIPE,
            text=True,
        )
        for spacing in (20, 35)
    ]
    for proc in procs:
        assert proc.wait(180) == 0, proc.stderr.read() if proc.stderr else ""
    summary = json.loads((base_dir / "out" / "summary.json").read_text())
    rows = (base_dir / "out" / "samples.csv").read_text().strip().splitlines()
    assert len(rows) - 1 == summary["samples"]
    assert output_leftovers(base_dir / "out") == []


# ------------------------------------------------------------------ 4. killed during the switch
KILLED_SWITCH = """
import sys
from pathlib import Path
from riskroute.outputs.staging import move_into_place, staging_folder
out = Path(sys.argv[1])
with staging_folder(out) as staging:
    for name in ("a.txt", "b.txt", "c"):
        if name == "c":
            (staging / name).mkdir()
            (staging / name / "tile.txt").write_text(sys.argv[2])
        else:
            (staging / name).write_text(sys.argv[2])
    move_into_place([staging / n for n in ("a.txt", "b.txt", "c")], out)
"""


def _switch(out: Path, text: str, kill_at: str | None = None) -> int:
    env = subprocess_env()
    if kill_at:
        env["RISKROUTE_KILL_AT"] = kill_at
    proc = subprocess.run(
        [sys.executable, "-c", KILLED_SWITCH, str(out), text], env=env, timeout=60
    )
    return proc.returncode


def _seen(out: Path) -> set[str]:
    """What a reader sees in the folder: the text of every output."""
    return {
        (out / name).read_text() if (out / name).exists() else "<missing>"
        for name in ("a.txt", "b.txt", "c/tile.txt")
    }


@pytest.mark.parametrize("step", STEPS)
def test_04_a_kill_at_any_step_of_the_switch_leaves_one_whole_run(tmp_path: Path, step) -> None:
    out = tmp_path / "out"
    assert _switch(out, "old") == 0
    (out / "notes.txt").write_text("the user's")  # a foreign file in the folder: untouched
    assert _switch(out, "new", kill_at=step) == -signal.SIGKILL
    seen = _seen(out)
    assert seen == ({"new"} if STEPS.index(step) >= STEPS.index("switched") else {"old"}), seen
    assert _switch(out, "next") == 0  # the next write cleans what the killed one left
    assert _seen(out) == {"next"}
    assert output_leftovers(out) == []
    assert (out / "notes.txt").read_text() == "the user's"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".riskroute")]


def test_04_a_real_run_killed_before_the_switch_leaves_the_earlier_run(base_dir: Path) -> None:
    assert riskroute(["run", "config.yaml", "-q", *DRAWS], base_dir).returncode == 0
    before = {n: (base_dir / "out" / n).read_bytes() for n in listing(base_dir / "out")}
    env = {**subprocess_env(), "RISKROUTE_KILL_AT": "linked"}
    proc = riskroute(
        ["run", "config.yaml", "-q", "--set", "simulation.draws=300"], base_dir, env=env
    )
    assert proc.returncode == -signal.SIGKILL
    after = {
        n: (base_dir / "out" / n).read_bytes()
        for n in listing(base_dir / "out")
        if not n.startswith(".")  # the killed run's staging folder, removed by the next run
    }
    assert after == before


def test_04_files_are_fsynced_before_the_switch(tmp_path: Path, monkeypatch) -> None:
    synced: list[str] = []
    real = os.fsync

    def fsync(fd: int) -> None:
        synced.append(os.readlink(f"/proc/self/fd/{fd}"))
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    out = tmp_path / "out"
    with staging_folder(out) as staging:
        (staging / "a.txt").write_text("x")
        move_into_place([staging / "a.txt"], out)
    assert any(p.endswith("/a.txt") and "/.riskroute/runs/" in p for p in synced), synced
    assert any(p.endswith("/.riskroute") for p in synced), synced  # the pointer's folder


# ------------------------------------------------------------------ 5. no file content in messages
SECRET = "ghp_S3CRETtoken0123456789abcdef"


@pytest.mark.parametrize(
    "name, text, changes",
    [
        (".env", f"GITHUB_TOKEN={SECRET}\n", {"wind": {"model": "observations", "file": ".env"}}),
        ("shadow", f"root:$6${SECRET}:19000:0:99999:7:::\n", {"wind": {"file": "shadow"}}),
        ("r.csv", f"GITHUB_TOKEN={SECRET}\n", {"route": {"file": "r.csv"}}),
        ("token.csv", f"{SECRET}\n", {"wind": {"file": "token.csv"}}),
        ("r.geojson", f'{{"type": "{SECRET}"}}', {"route": {"file": "r.geojson"}}),
        ("r.gpx", f"<{SECRET}/>", {"route": {"file": "r.gpx"}}),
        ("r.kml", f"<{SECRET}/>", {"route": {"file": "r.kml"}}),
    ],
    ids=[
        "env-as-wind",
        "shadow-as-wind",
        "env-as-csv-route",
        "bare-token-as-wind",
        "geojson-type",
        "gpx-root",
        "kml-root",
    ],
)
def test_05_no_content_of_a_wrong_file_is_echoed(base_dir: Path, name, text, changes) -> None:
    (base_dir / name).write_text(text)
    write_catalogue_config(base_dir, changes)
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    line = assert_one_line_error(result, (name,))
    assert SECRET not in line
    args = ["check", "config.yaml", "--format", "junit", "--output", "junit.xml", *DRAWS]
    assert invoke(args, base_dir).exit_code == 2
    assert SECRET not in (base_dir / "junit.xml").read_text()


def test_05_a_config_that_is_not_yaml_sections_is_described_not_echoed(base_dir: Path) -> None:
    (base_dir / ".env").write_text(f"GITHUB_TOKEN={SECRET}\nOTHER=1\n")
    result = invoke(["run", ".env", "-q"], base_dir)
    line = assert_one_line_error(result, (".env", "line 1", "mapping"))
    assert SECRET not in line
    result = invoke(["check", ".env", "--format", "junit"], base_dir)
    assert SECRET not in result.output


def test_05_a_wind_csv_with_a_known_column_still_names_its_columns(base_dir: Path) -> None:
    """Files of the right kind keep their helpful messages."""
    (base_dir / "w.csv").write_text("speed_mps,dir\n3,180\n")
    write_catalogue_config(base_dir, {"wind": {"file": "w.csv"}})
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert_one_line_error(result, ("w.csv", "line 1", "direction_deg"))


# ------------------------------------------------------------------ 6. GDAL never reaches out
class _Recorder:
    def __init__(self) -> None:
        import http.server

        self.requests: list[str] = []
        recorder = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                recorder.requests.append(self.path)
                self.send_response(404)
                self.end_headers()

            do_HEAD = do_GET

            def log_message(self, *args) -> None:
                pass

        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}"
        # a short poll: shutdown() waits for the loop's next look (0.5 s by default, per test)
        self.thread = threading.Thread(target=self.server.serve_forever, args=(0.02,), daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


@pytest.fixture
def recorder():
    server = _Recorder()
    yield server
    server.close()


def _vrt(source: str, relative: int = 0) -> str:
    return (
        '<VRTDataset rasterXSize="10" rasterYSize="10"><SRS>EPSG:4326</SRS>'
        "<GeoTransform>-74.0, 0.01, 0, 40.7, 0, -0.01</GeoTransform>"
        '<VRTRasterBand dataType="Float32" band="1"><SimpleSource>'
        f'<SourceFilename relativeToVRT="{relative}">{source}</SourceFilename>'
        "<SourceBand>1</SourceBand></SimpleSource></VRTRasterBand></VRTDataset>\n"
    )


@pytest.mark.parametrize(
    "key, changes",
    [
        ("population.file", {"population": {"file": "ssrf.vrt"}}),
        ("terrain.file", {"terrain": {"file": "ssrf.vrt"}}),
        ("shelter", {"harm": {"fatality": {"shelter_file": "ssrf.vrt"}}}),
    ],
    ids=["population", "terrain", "shelter"],
)
def test_06_a_vrt_with_a_remote_source_sends_no_request(
    base_dir: Path, recorder: _Recorder, key: str, changes: dict
) -> None:
    (base_dir / "ssrf.vrt").write_text(_vrt(f"/vsicurl/{recorder.url}/people.tif"))
    write_catalogue_config(base_dir, changes)
    for command in (
        ["run", "config.yaml", "-q", *DRAWS],
        ["check", "config.yaml", "--validate-only"],
    ):
        result = invoke(command, base_dir)
        assert result.exit_code == 2, result.output
        assert "ssrf.vrt" in result.output and "not a local file" in result.output
    nested = base_dir / "inner.vrt"
    nested.write_text(_vrt(f"{recorder.url}/people.tif"))
    (base_dir / "ssrf.vrt").write_text(_vrt("inner.vrt", relative=1))  # a VRT of a VRT
    assert invoke(["run", "config.yaml", "-q", *DRAWS], base_dir).exit_code == 2
    assert recorder.requests == []


@pytest.mark.parametrize(
    "text",
    [
        '<GDAL_WMS><Service name="WMS"><ServerUrl>{url}/wms</ServerUrl></Service></GDAL_WMS>',
        '{{"type": "FeatureCollection", "stac_version": "1.0.0", "href": "{url}/x.tif"}}',
        "<GDALTileIndexDataset><IndexDataset>{url}/index.gpkg</IndexDataset></GDALTileIndexDataset>",
    ],
    ids=["wms", "stac-json", "tile-index"],
)
def test_06_service_descriptions_are_refused_unopened(base_dir: Path, recorder, text) -> None:
    (base_dir / "pop.xml").write_text(text.format(url=recorder.url))
    write_catalogue_config(base_dir, {"population": {"file": "pop.xml"}})
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert_one_line_error(result, ("pop.xml",))
    assert recorder.requests == []


def test_06_a_vrt_of_local_files_runs(base_dir: Path) -> None:
    import rasterio

    with rasterio.open(base_dir / "population.tif") as src:
        t = src.transform
        head = (
            f'<VRTDataset rasterXSize="{src.width}" rasterYSize="{src.height}">'
            f"<SRS>{src.crs.to_wkt()}</SRS>"
            f"<GeoTransform>{t.c}, {t.a}, {t.b}, {t.f}, {t.d}, {t.e}</GeoTransform>"
            f'<VRTRasterBand dataType="{src.dtypes[0].capitalize()}" band="1">'
            f"<NoDataValue>{src.nodata}</NoDataValue>"
        )
    (base_dir / "local.vrt").write_text(
        head + '<SimpleSource><SourceFilename relativeToVRT="1">population.tif</SourceFilename>'
        "<SourceBand>1</SourceBand></SimpleSource></VRTRasterBand></VRTDataset>\n"
    )
    write_catalogue_config(base_dir, {"population": {"file": "local.vrt"}})
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert result.exit_code == 0, result.output


# ------------------------------------------------------------------ 7. --inputs-under
def test_07_inputs_under_refuses_what_resolves_outside(base_dir: Path, tmp_path_factory) -> None:
    outside = tmp_path_factory.mktemp("outside")
    (outside / "wind.csv").write_text((base_dir / "wind.csv").read_text())
    project = base_dir
    args = ["run", "config.yaml", "-q", *DRAWS, "--inputs-under", "."]
    assert invoke(args, project).exit_code == 0  # everything inside: runs
    write_catalogue_config(project, {"wind": {"file": str(outside / "wind.csv")}})
    assert_one_line_error(invoke(args, project), ("config.yaml", "wind.file", "--inputs-under"))
    (project / "link.csv").symlink_to(outside / "wind.csv")  # inside by name, outside in fact
    write_catalogue_config(project, {"wind": {"file": "link.csv"}})
    assert_one_line_error(invoke(args, project), ("wind.file", "outside"))
    write_catalogue_config(project, {"route": {"file": "../" * 12 + "etc/hostname"}})
    assert_one_line_error(invoke(args, project), ("route.file", "outside"))
    # the config itself is refused before it is read
    (outside / "c.yaml").write_text("version: 1\n")
    result = invoke([*args[:-1], str(project)], outside)
    assert result.exit_code == 2
    result = invoke(["run", str(outside / "c.yaml"), "--inputs-under", str(project)], project)
    assert_one_line_error(result, ("c.yaml", "CONFIG", "outside"))


def test_07_check_confines_every_config(base_dir: Path, tmp_path_factory) -> None:
    outside = tmp_path_factory.mktemp("outside")
    write_catalogue_config(
        base_dir, {"population": {"file": str(REPO / "data" / "nyc_population_100m.tif")}}
    )
    result = invoke(["check", "config.yaml", "--validate-only", "--inputs-under", "."], base_dir)
    assert result.exit_code == 2 and "population.file" in result.output
    del outside


# ------------------------------------------------------------------ 8. control characters
def test_08_control_characters_are_printed_escaped(base_dir: Path) -> None:
    write_catalogue_config(base_dir, {"name": "evil\x1b]0;pwned\x07\x1b[2J"})
    result = invoke(["run", "config.yaml", *DRAWS], base_dir)
    assert result.exit_code == 0, result.output
    assert "\x1b" not in result.output and "\x07" not in result.output
    assert "evil\\x1b]0;pwned\\x07" in result.output
    result = invoke(["check", "config.yaml", *DRAWS, "--set", "aircraft.mass_kg=-1"], base_dir)
    assert "\x1b" not in result.output


@pytest.mark.slow
def test_08_every_output_stays_well_formed_for_any_name(base_dir: Path) -> None:
    import csv
    import xml.dom.minidom

    name = 'a\x00b\x1b[31m\x85 & <x> "q" \ud800'
    formats = ["json", "csv", "geojson", "kml", "volumes", "geotiff", "html"]
    sora = {
        "contingency_volume": {"aircraft_type": "fixed_wing"},
        "adjacent_area": {"min_coverage": 0.5},
        "air_risk_class": "b",
    }
    (base_dir / "config.yaml").write_text(
        yaml.safe_dump(
            {
                **yaml.safe_load((base_dir / "config.yaml").read_text()),
                "sora": sora,
                "output": {"dir": "out", "formats": formats},
            }
        ).replace("name: bad input catalogue", 'name: "a\\0b\\e[31m\\N & <x> \\"q\\""')
    )
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert result.exit_code == 0, result.output
    out = base_dir / "out"
    for kml in ("route.kml", "volumes.kml"):
        xml.dom.minidom.parse(str(out / kml))
    for doc in ("summary.json", "route.geojson", "volumes.geojson", "report_data.json"):
        json.loads((out / doc).read_text(encoding="utf-8"))
    list(csv.reader((out / "samples.csv").open(encoding="utf-8")))
    args = ["check", "config.yaml", *DRAWS, "--format", "junit", "--output", "j.xml"]
    checked = invoke(args, base_dir)
    # the catalogue's flight over its dense raster is outside the specific category (no SAIL):
    # check fails it (issue 26), and the JUnit report of that failure carries the name too
    assert checked.exit_code == 1, checked.output
    assert "certified" in (base_dir / "j.xml").read_text(encoding="utf-8")
    xml.dom.minidom.parse(str(base_dir / "j.xml"))
    del name


# ------------------------------------------------------------------ 9. fleet route names
def test_09_fleet_routes_named_dot_and_dot_dot_stay_in_routes(base_dir: Path) -> None:
    (base_dir / "fl").mkdir()
    for stem in (".", ".."):  # the configs '..yaml' and '...yaml'
        config = write_catalogue_config(
            base_dir,
            {
                "route": {"file": "../route.geojson", "sample_spacing_m": 50},
                "population": {"file": "../population.tif"},
                "wind": {"file": "../wind.csv"},
                "output": {"formats": ["json"]},
            },
        )
        config.rename(base_dir / "fl" / f"{stem}.yaml")
    fleet = {
        "version": 1,
        "name": "dots",
        "routes": [
            {"config": "fl/..yaml", "flights_per_year": 10},
            {"config": "fl/...yaml", "flights_per_year": 10},
        ],
        "overrides": ["simulation.draws=120"],
        "target": {"fatalities_per_year": 1.0},
        "output": {"dir": "net/out"},
    }
    (base_dir / "fleet.yaml").write_text(yaml.safe_dump(fleet))
    result = invoke(["fleet", "fleet.yaml", "--quiet"], base_dir)
    assert result.exit_code == 0, result.output
    routes = base_dir / "net" / "out" / "routes"
    assert listing(routes) == ["_.", "_.."]
    assert (routes / "_." / "summary.json").is_file()
    assert listing(base_dir / "net" / "out") == [
        "fleet.csv",
        "fleet.geojson",
        "fleet.html",
        "fleet_summary.json",
        "routes",
    ] or "routes" in listing(base_dir / "net" / "out")
    assert not (base_dir / "net" / "summary.json").exists()
    assert not (base_dir / "net" / "out" / "summary.json").exists()


# ------------------------------------------------------------------ 10-17: one line, bounded
def one_line_process(args: list[str], cwd: Path, *, timeout: float = 90) -> str:
    """Run ``riskroute ARGS`` as a process; it must end with ONE error line and exit 2 in
    ``timeout`` seconds (a hang fails the test instead of hanging the suite)."""
    proc = riskroute(args, cwd, timeout=timeout)
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("riskroute: error: "), proc.stderr[-2000:]
    return lines[0]


@pytest.mark.parametrize(
    "target, changes",
    [
        ("/dev/zero", {"route": {"file": "/dev/zero", "format": "csv"}}),
        ("/dev/urandom", {"wind": {"file": "/dev/urandom"}}),
        ("fifo", {"route": {"file": "fifo.csv"}}),
        ("fifo", {"wind": {"file": "fifo.csv"}}),
    ],
    ids=["zero-route", "urandom-wind", "fifo-route", "fifo-wind"],
)
def test_10_devices_and_fifos_are_refused_unread(base_dir: Path, target, changes) -> None:
    os.mkfifo(base_dir / "fifo.csv")
    write_catalogue_config(base_dir, changes)
    line = one_line_process(["run", "config.yaml", "-q", *DRAWS], base_dir, timeout=60)
    assert "not a regular file" in line


def test_10_a_device_or_fifo_as_the_config(base_dir: Path) -> None:
    os.mkfifo(base_dir / "c.yaml")
    for config in ("/dev/zero", "c.yaml"):
        line = one_line_process(["run", config, "-q"], base_dir, timeout=60)
        assert config in line and "not a regular file" in line


def test_10_files_over_their_size_limit_are_refused_with_the_limit(base_dir: Path) -> None:
    with open(base_dir / "big.yaml", "wb") as handle:
        handle.truncate(9 << 20)  # 9 MiB (sparse): over the config's 8 MiB
    result = invoke(["run", "big.yaml", "-q"], base_dir)
    assert_one_line_error(result, ("big.yaml", "is 9 MiB", "at most 8 MiB"))
    with open(base_dir / "wind.csv", "ab") as handle:
        handle.truncate(65 << 20)
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert_one_line_error(result, ("wind.csv", "at most 64 MiB"))


def _kmz(d: Path, size: int) -> None:
    import zipfile

    with (
        zipfile.ZipFile(d / "bomb.kmz", "w", zipfile.ZIP_DEFLATED) as archive,
        archive.open("doc.kml", "w", force_zip64=True) as member,
    ):
        block = b" " * (1 << 20)
        for _ in range(size >> 20):
            member.write(block)


def test_11_a_kmz_bomb_is_refused_before_it_is_unpacked(base_dir: Path) -> None:
    _kmz(base_dir, 4 << 20)  # 4 MiB of spaces: ~1000 times its packed size
    write_catalogue_config(base_dir, {"route": {"file": "bomb.kmz"}})
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert_one_line_error(result, ("bomb.kmz", "doc.kml", "times its packed size"))


def test_11_a_kmz_unpacking_beyond_the_limit_is_refused(base_dir: Path) -> None:
    _kmz(base_dir, 257 << 20)
    write_catalogue_config(base_dir, {"route": {"file": "bomb.kmz"}})
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert_one_line_error(result, ("bomb.kmz", "257 MiB", "at most 256 MiB"))


def test_12_deeply_nested_json_is_one_line(base_dir: Path) -> None:
    deep = "[" * 100_000 + "]" * 100_000
    (base_dir / "deep.geojson").write_text(f'{{"type": "LineString", "coordinates": {deep}}}')
    write_catalogue_config(base_dir, {"route": {"file": "deep.geojson"}})
    one_line_process(["run", "config.yaml", "-q", *DRAWS], base_dir)
    (base_dir / "mid.geojson").write_text(
        '{"type": "LineString", "coordinates": ' + "[" * 500 + "]" * 500 + "}"
    )  # deep enough for the reader's recursion, not for json
    write_catalogue_config(base_dir, {"route": {"file": "mid.geojson"}})
    line = one_line_process(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert "nests deeper than" in line


def test_12_a_deep_summary_json_is_one_line_for_report(base_dir: Path) -> None:
    formats = ["json", "csv", "geojson", "geotiff"]
    write_catalogue_config(base_dir, {"output": {"formats": formats}})
    assert invoke(["run", "config.yaml", "-q", *DRAWS], base_dir).exit_code == 0
    assert invoke(["report", "config.yaml", "--format", "html"], base_dir).exit_code == 0
    summary = base_dir / "out" / "summary.json"
    summary.write_text('{"a": ' + "[" * 100_000 + "]" * 100_000 + "}")
    line = one_line_process(["report", "config.yaml", "--format", "html"], base_dir)
    assert "summary.json" in line


def test_13_a_sparse_raster_of_200000_squared_cells_is_refused_in_bounded_memory(
    base_dir: Path,
) -> None:
    import resource

    import rasterio
    from rasterio.transform import from_origin

    n = 200_000
    profile = {"driver": "GTiff", "width": n, "height": n, "count": 1, "dtype": "float32"}
    with rasterio.open(
        base_dir / "sparse.tif",
        "w",
        **profile,
        crs="EPSG:4326",
        transform=from_origin(-74.3, 40.95, 0.6 / n, 0.45 / n),
        tiled=True,
        sparse_ok=True,
        compress="deflate",
    ):
        pass
    sora = {
        "contingency_volume": {"aircraft_type": "fixed_wing"},
        "adjacent_area": {"min_coverage": 0.5},
        "air_risk_class": "b",
    }
    write_catalogue_config(
        base_dir, {"population": {"file": "sparse.tif", "nodata": "zero"}, "sora": sora}
    )
    line = one_line_process(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert "sparse.tif" in line and "25,000,000" in line
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    assert peak_mb < 1500, peak_mb  # was 3.6 GB


@pytest.mark.parametrize("west, span", [(-90, 180), (-170, 340)], ids=["20000km", "37800km"])
def test_13_a_route_longer_than_the_limit_is_refused(base_dir: Path, west, span) -> None:
    points = [[west + span * k / 10, 0.0] for k in range(11)]  # along the equator
    (base_dir / "long.geojson").write_text(
        json.dumps({"type": "LineString", "coordinates": points})
    )
    write_catalogue_config(base_dir, {"route": {"file": "long.geojson"}})
    result = invoke(["run", "config.yaml", "-q", *DRAWS], base_dir)
    assert_one_line_error(result, ("long.geojson", "at most 5,000 km"))


@pytest.mark.parametrize("value", ["a\x07b", "a\x1bb", "a\x00b"])
def test_14_a_control_character_in_set_is_one_line(base_dir: Path, value: str) -> None:
    result = invoke(["run", "config.yaml", "-q", "--set", f"name={value}"], base_dir)
    line = assert_one_line_error(result, ("--set name=", "not valid YAML"))
    assert value[1] not in line  # printed escaped


def test_15_a_ulog_with_garbage_after_its_header_is_refused_in_bounded_time(
    base_dir: Path,
) -> None:
    import random

    rng = random.Random(1)
    header = b"ULog\x01\x12\x35\x01" + bytes(8)
    (base_dir / "log.ulg").write_bytes(header + bytes(rng.getrandbits(8) for _ in range(4000)))
    write_catalogue_config(base_dir, {"route": {"file": "log.ulg"}})
    start = time.monotonic()
    line = one_line_process(["run", "config.yaml", "-q", *DRAWS], base_dir, timeout=60)
    assert "log.ulg" in line and "no progress" in line
    assert time.monotonic() - start < 45


@pytest.mark.parametrize(
    "address, words",
    [
        ("tcp://256.1.1.1:99999", ("tcp://256.1.1.1:99999", "not a scheduler address")),
        ("tcp://127.0.0.1:70000", ("port must be 1-65535",)),
        ("http://127.0.0.1:8786", ("tcp://HOST:PORT",)),
    ],
)
def test_16_a_malformed_scheduler_address_is_one_line(base_dir: Path, address, words) -> None:
    result = invoke(["check", "config.yaml", "--scheduler", address], base_dir)
    assert_one_line_error(result, ("--scheduler", *words))


def test_16_a_scheduler_nobody_listens_at_fails_in_seconds(base_dir: Path) -> None:
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as probe:  # a free loopback port nobody listens at
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    start = time.monotonic()
    line = one_line_process(
        ["check", "config.yaml", "--validate-only", "--scheduler", f"tcp://127.0.0.1:{port}"],
        base_dir,
    )
    assert f"tcp://127.0.0.1:{port}" in line and "cannot connect" in line
    assert time.monotonic() - start < 20  # was 31 s; 3 s of it is the probe, the rest start-up


def test_17_a_tiny_sample_spacing_names_its_key_without_a_warning(base_dir: Path) -> None:
    line = one_line_process(
        ["run", "config.yaml", "-q", "--set", "route.sample_spacing_m=1e-300"], base_dir
    )
    assert "route.sample_spacing_m" in line and "samples" in line


def test_17_a_full_disk_names_the_output_folder(base_dir: Path, monkeypatch) -> None:
    import errno

    from riskroute.outputs import samples_csv

    assert invoke(["run", "config.yaml", "-q", *DRAWS], base_dir).exit_code == 0
    before = (base_dir / "out" / "summary.json").read_bytes()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(samples_csv, "write_samples_csv", full)
    result = invoke(["run", "config.yaml", "-q", "--set", "simulation.draws=300"], base_dir)
    line = assert_one_line_error(result, ("config.yaml", "output.dir", "No space left on device"))
    assert str(base_dir / "out") in line or "out" in line.split("output.dir", 1)[1]
    assert (base_dir / "out" / "summary.json").read_bytes() == before


def test_02_convert_never_replaces_its_route_even_with_force(base_dir: Path) -> None:
    before = (base_dir / "route.kml").read_bytes()
    for extra in ([], ["--force"]):
        args = ["convert", "route.kml", "--to", "kml", "--speed", "10", "-o", "route.kml", *extra]
        assert_one_line_error(invoke(args, base_dir), ("route.kml", "--output", "input ROUTE"))
    assert (base_dir / "route.kml").read_bytes() == before


def test_01_the_library_refuses_too_when_it_writes(base_dir: Path) -> None:
    """write_outputs itself refuses (fleet routes and library callers reach it directly)."""
    from riskroute.config import load_config
    from riskroute.errors import InputError
    from riskroute.outputs import write_outputs
    from riskroute.pipeline import run_config

    config = load_config(base_dir / "config.yaml", ["simulation.draws=200"])
    outcome = run_config(config)
    before = (base_dir / "route.geojson").read_bytes()
    with pytest.raises(InputError, match=r"would replace the input route\.file"):
        write_outputs(outcome, base_dir, ["json", "geojson"], config_file=config.path)
    assert (base_dir / "route.geojson").read_bytes() == before


def test_07_fleet_confines_the_fleet_file_and_every_route(base_dir: Path) -> None:
    (base_dir / "fl").mkdir()
    config = write_catalogue_config(
        base_dir,
        {
            "route": {"file": "../route.geojson", "sample_spacing_m": 50},
            "population": {"file": str(REPO / "data" / "nyc_population_100m.tif")},  # outside
            "wind": {"file": "../wind.csv"},
            "output": {"formats": ["json"]},
        },
    )
    config.rename(base_dir / "fl" / "r.yaml")
    fleet = {
        "version": 1,
        "name": "confined",
        "routes": [{"config": "fl/r.yaml", "flights_per_year": 10}],
        "overrides": ["simulation.draws=120"],
        "target": {"fatalities_per_year": 1.0},
    }
    (base_dir / "fleet.yaml").write_text(yaml.safe_dump(fleet))
    result = invoke(["fleet", "fleet.yaml", "--quiet", "--inputs-under", "."], base_dir)
    assert result.exit_code == 2
    assert "population.file" in result.output and "--inputs-under" in result.output
    result = invoke(["fleet", "fleet.yaml", "--quiet", "--inputs-under", "fl"], base_dir)
    assert_one_line_error(result, ("fleet.yaml", "FLEET", "outside"))


@pytest.mark.parametrize("suffix", ["pdf", "svg"])
def test_02_descent_recognises_its_own_pdf_and_svg(tmp_path: Path, suffix: str) -> None:
    args = ["descent", "--aircraft", "talon", "--altitude", "50", "--draws", "200"]
    assert invoke([*args, "--plot", f"d.{suffix}"], tmp_path).exit_code == 0
    result = invoke([*args, "--plot", f"d.{suffix}"], tmp_path)
    assert result.exit_code == 0, result.output


def test_04_without_symbolic_links_the_files_are_moved_one_by_one(
    tmp_path: Path, monkeypatch
) -> None:
    """A FAT drive or a share without symbolic links: the run still writes (fsynced files)."""
    import errno

    def no_links(*args, **kwargs):
        raise OSError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "symlink", no_links)
    out = tmp_path / "out"
    for text in ("old", "new"):
        with staging_folder(out) as staging:
            (staging / "a.txt").write_text(text)
            move_into_place([staging / "a.txt"], out)
    assert (out / "a.txt").read_text() == "new" and not (out / "a.txt").is_symlink()


# ------------------------------------------------------------------ 13. below the limits: completes
def test_13_just_below_the_limits_completes(tmp_path: Path) -> None:
    """A route of 4,990 km samples; a window of exactly the cell limit is allowed, one cell
    more is refused (before any allocation)."""
    import numpy as np

    from riskroute.errors import InputError
    from riskroute.input_limits import MAX_RASTER_CELLS, MAX_ROUTE_LENGTH_M
    from riskroute.population.local_raster import check_window_cells
    from riskroute.route import GEOD, Waypoints, sample_route

    lon_end, _, _ = GEOD.fwd(0.0, 0.0, 90.0, MAX_ROUTE_LENGTH_M - 10_000)
    lon = np.linspace(0.0, lon_end, 11)
    n = lon.size
    waypoints = Waypoints(
        lon=lon,
        lat=np.zeros(n),
        altitude_m=np.full(n, 80.0),
        speed_mps=np.full(n, 20.0),
        source=str(tmp_path / "r.geojson"),
        format="geojson",
    )
    samples = sample_route(waypoints, 10_000.0, default_altitude_m=None, default_speed_mps=None)
    assert 490 <= len(samples.lon) <= 510
    check_window_cells(tmp_path / "p.tif", 5_000, MAX_RASTER_CELLS // 5_000)
    with pytest.raises(InputError, match="25,000,000"):
        check_window_cells(tmp_path / "p.tif", 5_000, MAX_RASTER_CELLS // 5_000 + 1)
