"""Rasters by URL: ``population.file`` (and ``terrain.file``, ``harm.fatality.shelter_file``)
as the URL of a Cloud-Optimised GeoTIFF, read in windows from a local HTTP server on 127.0.0.1
that serves byte ranges and counts the bytes it sends; cached on disk; one line offline; the URL,
size and ETag in the provenance; only explicit https:// (or loopback http://) URLs."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin

from helpers import REPO, assert_one_line_error, invoke, subprocess_env

CONFIG = REPO / "configs" / "brooklyn_nta.yaml"


class _Served:
    """What the server sent: bytes of file content, and the requests."""

    def __init__(self, files: dict[str, Path], redirect: dict[str, str]):
        self.files = files
        self.redirect = redirect
        self.bytes = 0
        self.etag = True
        self.requests: list[str] = []
        self.lock = threading.Lock()


def _handler(served: _Served):
    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args):  # quiet
            pass

        def _file(self) -> Path | None:
            with served.lock:
                served.requests.append(f"{self.command} {self.path} {self.headers.get('Range')}")
            if self.path in served.redirect:
                self.send_response(302)
                self.send_header("Location", served.redirect[self.path])
                self.end_headers()
                return None
            path = served.files.get(self.path)
            if path is None:
                self.send_error(404)
            return path

        def _headers(self, path: Path, status: int, length: int, extra=()):
            self.send_response(status)
            self.send_header("Accept-Ranges", "bytes")
            self.send_header("Content-Type", "image/tiff")
            self.send_header("Content-Length", str(length))
            if served.etag:
                self.send_header("ETag", f'"v1-{path.stat().st_size}"')
            for name, value in extra:
                self.send_header(name, value)
            self.end_headers()

        def do_HEAD(self):
            path = self._file()
            if path is not None:
                self._headers(path, 200, path.stat().st_size)

        def do_GET(self):
            path = self._file()
            if path is None:
                return
            size = path.stat().st_size
            spec = self.headers.get("Range")
            start, end = 0, size - 1
            if spec and spec.startswith("bytes="):
                first, _, last = spec[6:].split(",")[0].partition("-")
                start = int(first)
                end = min(int(last), size - 1) if last else size - 1
            with path.open("rb") as handle:
                handle.seek(start)
                body = handle.read(end - start + 1)
            extra = [("Content-Range", f"bytes {start}-{end}/{size}")] if spec else []
            self._headers(path, 206 if spec else 200, len(body), extra)
            self.wfile.write(body)
            with served.lock:
                served.bytes += len(body)

    return Handler


@pytest.fixture(scope="module")
def big_cog(tmp_path_factory) -> Path:
    """A 3000 × 3000 COG of 100 m UTM cells (300 km square around Brooklyn), people per km²,
    noisy so that it compresses little: ~30 MB."""
    path = tmp_path_factory.mktemp("cog") / "population_km2.tif"
    rng = np.random.default_rng(1)
    n = 3000
    data = (5_000.0 + 1_000.0 * rng.random((n, n))).astype(np.float32)
    west, north = 585_000.0 - 150_000.0, 4_503_000.0 + 150_000.0
    with rasterio.open(
        path,
        "w",
        driver="COG",
        width=n,
        height=n,
        count=1,
        dtype="float32",
        crs="EPSG:32618",
        transform=from_origin(west, north, 100.0, 100.0),
        compress="deflate",
        blocksize=256,
    ) as dst:
        dst.write(data, 1)
        dst.update_tags(units="people_per_km2")
    return path


@pytest.fixture
def server(big_cog, tmp_path):
    served = _Served({"/pop/population_km2.tif": big_cog}, {"/moved.tif": "file:///etc/passwd"})
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), _handler(served))
    # a short poll: shutdown() waits for the loop's next look (0.5 s by default, per test)
    thread = threading.Thread(target=httpd.serve_forever, args=(0.02,), daemon=True)
    thread.start()
    served.base = f"http://127.0.0.1:{httpd.server_address[1]}"  # type: ignore[attr-defined]
    yield served
    httpd.shutdown()
    httpd.server_close()


def _run(tmp_path: Path, url: str, out: str, *more: str):
    return invoke(_args(tmp_path, url, out, *more))


def _args(tmp_path: Path, url: str, out: str, *more: str) -> list[str]:
    return [
        "run",
        str(CONFIG),
        "--out",
        str(tmp_path / out),
        "--quiet",
        "--set",
        f"population.file={url}",
        "--set",
        "population.column=null",
        "--set",
        "population.resolution_m=null",
        "--set",
        "population.source=null",
        "--set",
        "simulation.draws=1000",
        *more,
    ]


def test_a_run_reads_a_small_part_of_a_large_remote_cog_and_caches_it(
    server, big_cog, tmp_path, monkeypatch
):
    monkeypatch.setenv("RISKROUTE_CACHE_DIR", str(tmp_path / "cache"))
    url = f"{server.base}/pop/population_km2.tif"
    first = _run(tmp_path, url, "a")
    assert first.exit_code in (0, 1), first.output
    size = big_cog.stat().st_size
    assert size > 20_000_000
    read_first = server.bytes
    # a 1.1 km route on a 300 km raster: the header and block index, the first and last
    # block (the open's probe for a truncated file) and the footprint's windows; the blocks of
    # this noisy raster are ~250 kB each. Measured 1.74 MB of 38.8 MB (4.5 %); bound 10 %
    assert 0 < read_first < 0.10 * size, (read_first, size)
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    population = summary["inputs"]["population"]
    assert population["file"] == url
    assert population["sha256"] is None
    assert population["remote"] == {
        "url": url,
        "size": size,
        "etag": f'"v1-{size}"',
        "last_modified": None,
    }
    # the same people as the file read locally
    before_local = server.bytes
    local = _run(tmp_path, str(big_cog), "local")
    local_bytes = server.bytes - before_local  # none: a local file
    assert local.exit_code == first.exit_code, local.output
    local_summary = json.loads((tmp_path / "local" / "summary.json").read_text())
    assert summary["fatalities_per_flight_hour"] == local_summary["fatalities_per_flight_hour"]
    # a second run, in a process of its own (GDAL's in-memory cache gone), reads the cell
    # windows from the disk cache: only the header and block index again (measured ~1 %)
    assert list((tmp_path / "cache" / "remote").glob("*/values-b1-*.npy"))
    env = {**subprocess_env(), "RISKROUTE_CACHE_DIR": str(tmp_path / "cache")}
    args = _args(tmp_path, url, "b")
    second = subprocess.run(
        [sys.executable, "-m", "riskroute", *args], env=env, capture_output=True, text=True
    )
    assert second.returncode == first.exit_code, second.stderr
    again = server.bytes - read_first - local_bytes
    assert again < 0.25 * read_first, (again, read_first)


def test_offline_is_one_line(big_cog, tmp_path):
    import socket

    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    result = _run(tmp_path, f"http://127.0.0.1:{port}/pop.tif", "x")
    assert_one_line_error(
        result, (f"http://127.0.0.1:{port}/pop.tif", "cannot reach the server", "download")
    )


def test_a_redirect_is_not_followed(server, tmp_path):
    result = _run(tmp_path, f"{server.base}/moved.tif", "x")
    assert_one_line_error(result, ("moved.tif", "redirects (HTTP 302)", "follows no redirects"))
    assert [r.split()[0] for r in server.requests] == ["HEAD"]


def test_a_missing_remote_file_is_one_line(server, tmp_path):
    result = _run(tmp_path, f"{server.base}/nothing.tif", "x")
    assert_one_line_error(result, ("nothing.tif", "HTTP 404"))


def test_inputs_under_refuses_a_url(server, tmp_path):
    url = f"{server.base}/pop/population_km2.tif"
    result = _run(tmp_path, url, "x", "--inputs-under", str(REPO))
    assert_one_line_error(result, ("population.file", "is a URL", "--inputs-under"))
    assert server.requests == []


def test_terrain_and_shelter_rasters_by_url_are_read_too(server, tmp_path, monkeypatch):
    monkeypatch.setenv("RISKROUTE_CACHE_DIR", str(tmp_path / "cache"))
    shelter = tmp_path / "shelter.tif"
    with rasterio.open(server.files["/pop/population_km2.tif"]) as src:
        profile = src.profile
    profile.update(driver="GTiff", width=64, height=64, tiled=False)
    profile["transform"] = from_origin(583_000.0, 4_506_000.0, 100.0, 100.0)
    profile.pop("blockxsize", None)
    profile.pop("blockysize", None)
    with rasterio.open(shelter, "w", **profile) as dst:
        dst.write(np.full((64, 64), 0.7, dtype=np.float32), 1)
    server.files["/shelter.tif"] = shelter
    result = _run(
        tmp_path,
        f"{server.base}/pop/population_km2.tif",
        "s",
        "--set",
        f"harm.fatality.shelter_file={server.base}/shelter.tif",
    )
    assert result.exit_code in (0, 1), result.output
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert summary["inputs"]["shelter"]["remote"]["url"] == f"{server.base}/shelter.tif"
    assert any(r.startswith("GET /shelter.tif") for r in server.requests)


def test_a_redirect_after_the_head_request_does_not_reach_a_local_file(server, tmp_path):
    # the server answers HEAD but sends GDAL's GET elsewhere: curl follows no redirect to
    # file:// (its default protocols for redirects), so the open fails as one line
    served = server.files["/pop/population_km2.tif"]
    server.files["/switch.tif"] = served
    original = server.redirect.copy()

    class Switch(dict):
        def __contains__(self, key):
            return key == "/switch.tif" and server.requests[-1].startswith("GET")

        def __getitem__(self, key):
            return f"file://{served}"

    server.redirect = Switch(original)
    result = _run(tmp_path, f"{server.base}/switch.tif", "x")
    assert_one_line_error(result, ("switch.tif", "cannot read the population raster at this URL"))
    assert any(r.startswith("GET /switch.tif") for r in server.requests)  # GDAL was sent away


def test_the_report_says_the_raster_was_read_by_url(server, tmp_path, monkeypatch):
    monkeypatch.setenv("RISKROUTE_CACHE_DIR", str(tmp_path / "cache"))
    url = f"{server.base}/pop/population_km2.tif"
    result = _run(tmp_path, url, "r", "--set", "output.formats=[json,html]")
    assert result.exit_code in (0, 1), result.output
    html = (tmp_path / "r" / "report.html").read_text()
    size = server.files["/pop/population_km2.tif"].stat().st_size
    assert f"read by URL: {size} bytes, ETag &#34;v1-{size}&#34;" in html


def test_without_an_etag_or_last_modified_nothing_is_kept_on_disk(server, tmp_path, monkeypatch):
    monkeypatch.setenv("RISKROUTE_CACHE_DIR", str(tmp_path / "cache"))
    server.etag = False
    result = _run(tmp_path, f"{server.base}/pop/population_km2.tif", "n")
    assert result.exit_code in (0, 1), result.output
    assert not (tmp_path / "cache" / "remote").exists()
    remote = json.loads((tmp_path / "n" / "summary.json").read_text())["inputs"]["population"]
    assert remote["remote"]["etag"] is None
