"""map.html in a real browser: every bundled config's page loads in headless Chromium without a
JavaScript error, shows every route sample, the overlays and the SORA volumes, opens a sample's
popup with the numbers of samples.csv, and toggles an overlay.

Chromium and its driver are Debian's (``chromium``, ``chromium-driver``), driven by Selenium;
``.ci/run`` installs them. The runs use 1,000 draws (the page shows what the run computed, so the
draws do not matter here) and write json, csv and web only.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest

from helpers import REPO, invoke, run_quick

CONFIGS = sorted((REPO / "configs").glob("*.yaml"))
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    if CHROMIUM is None or DRIVER is None:
        pytest.skip("headless Chromium or chromedriver not installed (.ci/run installs them)")
    options = Options()
    options.binary_location = CHROMIUM
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1200,800",
        f"--user-data-dir={tmp_path_factory.mktemp('chromium')}",
    ):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _page(config: Path, out: Path) -> tuple[Path, list[dict[str, str]]]:
    result = run_quick(config, out, "json,csv,web", 1000)
    assert result.exit_code in (0, 1), result.output
    with (out / "samples.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    return out / "map.html", rows


def _errors(driver) -> list[str]:
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


@pytest.mark.slow
def test_every_bundled_page_works_in_a_browser(browser, tmp_path):
    from selenium.webdriver.common.by import By

    checked = []
    for config in CONFIGS:
        page, rows = _page(config, tmp_path / config.stem)
        browser.get(page.as_uri())
        assert _errors(browser) == [], config.name
        counts = browser.execute_script(
            "const r = window.riskroute; return [r.markers.length, r.data.sample_count,"
            " Object.keys(r.overlays).length, Object.keys(r.volumes).length,"
            " r.hotspots.getLayers().length];"
        )
        markers, sample_count, overlays, volumes, hotspots = counts
        assert sample_count == len(rows) and markers == len(rows), config.name
        assert overlays == 2, config.name  # population and impact density
        has_sora = any(line.startswith("sora:") for line in config.read_text().splitlines())
        assert volumes == (4 if has_sora else 0), config.name
        assert 1 <= hotspots <= 5
        # a sample's popup holds its row of samples.csv
        k = len(rows) // 2
        text = browser.execute_script(
            "const m = window.riskroute.markers[arguments[0]]; m.openPopup();"
            " return m.getPopup().getElement().innerText;",
            k,
        )
        row = rows[k]
        rate = float(row["fatality_rate_per_hour"])
        shown_rate = f"{rate:.2e}" if rate and abs(rate) < 1e-3 else f"{rate:.3g}"
        assert f"sample {k + 1} of {len(rows)}" in text, text
        assert f"lon {float(row['lon']):.5f}, lat {float(row['lat']):.5f}" in text, text
        assert f"{shown_rate} /h" in text, (text, rate)
        assert f"height\t{float(row['altitude_m']):.4g} m" in text, text
        assert f"speed\t{float(row['speed_mps']):.4g} m/s" in text, text
        # toggling an overlay in the layers control adds it to the map
        name = "population density [people/km²]"
        assert not browser.execute_script(
            "return window.riskroute.map.hasLayer(window.riskroute.overlays[arguments[0]]);", name
        )
        box = browser.find_element(
            By.XPATH, f"//label[span[contains(normalize-space(.), '{name}')]]//input"
        )
        box.click()
        assert browser.execute_script(
            "return window.riskroute.map.hasLayer(window.riskroute.overlays[arguments[0]]);", name
        )
        assert _errors(browser) == [], config.name
        checked.append(config.stem)
    assert len(checked) == len(CONFIGS) >= 10


@pytest.mark.slow  # with the others: one browser for the module
def test_a_hostile_name_is_text_on_the_page(browser, tmp_path):
    """A study name with markup shows as text: no element, no script run."""
    config = REPO / "configs" / "queens_survey.yaml"
    out = tmp_path / "hostile"
    name = "</script><img src=x onerror=\"document.title='pwned'\"><b>x</b>"
    result = run_quick(config, out, "json,csv,web", 500, f"name={name}")
    assert result.exit_code in (0, 1), result.output
    browser.get((out / "map.html").as_uri())
    assert _errors(browser) == []
    assert browser.execute_script("return document.querySelectorAll('img[src=x], b').length;") == 0
    assert browser.title == f"{name}: ground risk map (riskroute)"  # the onerror never ran
    shown = browser.execute_script("return document.querySelector('.rr-panel h1').textContent;")
    assert shown == name


@pytest.mark.slow  # with the others: one browser for the module
def test_the_map_and_plan_pages_show_the_risk_and_their_lines(browser, tmp_path):
    """`riskroute map` and `riskroute plan` write map.html too: the risk over headings shown from
    the start, the config's route (map) or the planned route, the straight line and the no-fly
    area (plan), no JavaScript error."""
    config = REPO / "configs" / "brooklyn_map.yaml"
    draws = ["--set", "simulation.draws=1000"]
    made = invoke(["map", str(config), "--out", str(tmp_path / "m"), "--quiet", *draws])
    assert made.exit_code == 0, made.output
    planned = invoke(
        [
            "plan",
            str(config),
            "--from",
            "-74.0000,40.6960",
            "--to",
            "-73.9800,40.6800",
            "--out",
            str(tmp_path / "p"),
            "--quiet",
            *draws,
        ]
    )
    assert planned.exit_code in (0, 1), planned.output
    for folder, lines in (
        ("m", ["route"]),
        ("p", ["planned route", "straight line A–B", "no-fly area"]),
    ):
        browser.get((tmp_path / folder / "map.html").as_uri())
        assert _errors(browser) == [], folder
        shown = browser.execute_script(
            "const r = window.riskroute; return [Object.keys(r.lines), r.markers.length,"
            " r.map.hasLayer(r.overlays['risk, mean over headings [1/h]'])];"
        )
        assert shown == [lines, 0, True], folder


def test_the_fleet_page_shows_every_route_with_its_samples(browser, tmp_path):
    """`riskroute fleet` writes map.html: one layer per route with every sample, one legend, the
    fleet's hotspots, each route's population and impact overlays; a sample's popup names its
    route and holds its row of that route's samples.csv; an overlay toggles; fleet.html links
    the page."""
    from selenium.webdriver.common.by import By

    routes = {"queens_survey": 300, "staten_island": 1000}
    fleet = tmp_path / "fleet.yaml"
    fleet.write_text(
        "version: 1\nname: two routes\nroutes:\n"
        + "".join(
            f"  - {{config: {REPO / 'configs' / name}.yaml, flights_per_year: {n}}}\n"
            for name, n in routes.items()
        )
        + 'overrides: ["simulation.draws=1000", "output.formats=[json, csv, geotiff]"]\n'
        + f"output: {{dir: {tmp_path / 'out'}, formats: [json, html, web]}}\n",
        encoding="utf-8",
    )
    result = invoke(["fleet", str(fleet), "--quiet"])
    assert result.exit_code in (0, 1), result.output
    out = tmp_path / "out"
    assert 'href="map.html"' in (out / "fleet.html").read_text(encoding="utf-8")
    browser.get((out / "map.html").as_uri())
    assert _errors(browser) == []
    shown = browser.execute_script(
        "const r = window.riskroute; const n = {};"
        " Object.entries(r.routeMarkers).forEach(([k, v]) => { n[k] = v.length; });"
        " return [n, Object.keys(r.overlays).sort(), r.hotspots.getLayers().length,"
        " r.data.legend.stops.length, r.routes[arguments[0]] !== undefined"
        " && r.map.hasLayer(r.routes[arguments[0]])];",
        "staten_island",
    )
    counts, overlays, hotspots, stops, on = shown
    # the view: every route left of the layers control and the legend panel (a narrow window,
    # where the routes' extent fills the width)
    browser.set_window_size(760, 1000)
    browser.get((out / "map.html").as_uri())
    clear = browser.execute_script(
        "const r = window.riskroute; const b = r.route.getBounds();"
        " const east = r.map.latLngToContainerPoint(b.getNorthEast()).x;"
        " const left = Math.min(...Array.from("
        "document.querySelectorAll('.leaflet-right .leaflet-control'),"
        " (c) => c.getBoundingClientRect().left));"
        " return [east, left];"
    )
    browser.set_window_size(1200, 800)
    browser.get((out / "map.html").as_uri())
    assert clear[0] < clear[1], clear
    rows = {}
    for name in routes:
        with (out / "routes" / name / "samples.csv").open(newline="") as f:
            rows[name] = list(csv.DictReader(f))
    assert counts == {name: len(rows[name]) for name in routes}
    assert overlays == sorted(
        f"{kind}: {name}"
        for kind in ("population density [people/km²]", "impact probability density [1/km²]")
        for name in routes
    )
    assert 1 <= hotspots <= 10 and stops == 5 and on
    # every route's SORA volumes, one switchable layer per band, each naming its route
    bands = browser.execute_script(
        "const v = window.riskroute.volumes; const out = {};"
        " Object.entries(v).forEach(([band, layer]) => {"
        " out[band] = layer.getLayers().map((l) => l.feature.properties.route).sort(); });"
        " return out;"
    )
    assert set(bands) == {
        "flight_geography",
        "contingency_volume",
        "ground_risk_buffer",
        "adjacent_area",
    }
    assert all(names == sorted(routes) for names in bands.values()), bands
    # a sample's popup: its route, and its row of that route's samples.csv
    name = "staten_island"
    table = rows[name]
    rate = [float(r["fatality_rate_per_hour"]) * float(r["dt_s"]) for r in table]
    k = max(range(len(table)), key=rate.__getitem__)  # the riskiest sample
    text = browser.execute_script(
        "const m = window.riskroute.routeMarkers[arguments[0]][arguments[1]]; m.openPopup();"
        " return m.getPopup().getElement().innerText;",
        name,
        k,
    )
    row = table[k]
    value = float(row["fatality_rate_per_hour"])
    assert f"sample {k + 1} of {len(table)}" in text, text
    assert f"route\t{name}" in text, text
    assert f"lon {float(row['lon']):.5f}, lat {float(row['lat']):.5f}" in text, text
    assert f"{value:.2e} /h" in text, (text, value)
    assert f"height\t{float(row['altitude_m']):.4g} m" in text, text
    assert f"speed\t{float(row['speed_mps']):.4g} m/s" in text, text
    share = 100 * rate[k] / sum(rate)
    shown_share = f"{share:.2e}" if abs(share) < 1e-3 else f"{float(f'{share:.3g}'):g}"
    assert f"share of the flight's risk\t{shown_share} %" in text, (text, share)
    # toggling a route's overlay in the layers control adds it to the map
    layer = f"population density [people/km²]: {name}"
    assert not browser.execute_script(
        "return window.riskroute.map.hasLayer(window.riskroute.overlays[arguments[0]]);", layer
    )
    box = browser.find_element(
        By.XPATH, f"//label[span[contains(normalize-space(.), '{layer}')]]//input"
    )
    box.click()
    assert browser.execute_script(
        "return window.riskroute.map.hasLayer(window.riskroute.overlays[arguments[0]]);", layer
    )
    assert _errors(browser) == []


def test_a_hostile_route_name_is_text_on_the_fleet_page(browser, tmp_path):
    """A fleet route named by a config file with markup in its name: the layers control, the
    popups and the hotspots' tooltips show it as text; no element is made, no script runs."""
    from selenium.webdriver.common.by import By

    for folder in ("data", "sample_routes"):
        (tmp_path / folder).symlink_to(REPO / folder)
    name = "<img src=x onerror=document.title=1>"
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / f"{name}.yaml").write_text(
        (REPO / "configs" / "queens_survey.yaml").read_text(encoding="utf-8"), encoding="utf-8"
    )
    (tmp_path / "fleet.yaml").write_text(
        "version: 1\nname: hostile\nroutes:\n"
        '  - {config: "configs/*.yaml", flights_per_year: 10}\n'
        'overrides: ["simulation.draws=300", "output.formats=[json, csv]"]\n'
        "output: {dir: out, formats: [json, web]}\n",
        encoding="utf-8",
    )
    result = invoke(["fleet", "fleet.yaml", "--quiet"], tmp_path)
    assert result.exit_code in (0, 1), result.output
    browser.get((tmp_path / "out" / "map.html").as_uri())
    assert _errors(browser) == []
    browser.execute_script(
        "const r = window.riskroute; r.routeMarkers[arguments[0]][0].openPopup();"
        " r.hotspots.getLayers().forEach((h) => h.openTooltip());",
        name,
    )
    assert browser.execute_script("return document.querySelectorAll('img[src=x]').length;") == 0
    assert browser.title == "hostile: ground risk map (riskroute)"  # the onerror never ran
    labels = [
        e.text for e in browser.find_elements(By.CSS_SELECTOR, ".leaflet-control-layers label")
    ]
    assert f"route: {name}" in labels, labels
    popup = browser.find_element(By.CSS_SELECTOR, ".rr-popup").text
    assert name in popup, popup
    assert _errors(browser) == []


def test_a_tile_basemap_is_a_layer_under_the_data_with_its_attribution(
    browser, tmp_path, monkeypatch
):
    """With tiles configured the page loads them from their server (here 127.0.0.1) as a Leaflet
    tile layer under the data, with the attribution as text; without, it has no tile layer."""
    from selenium.webdriver.support.ui import WebDriverWait

    from helpers import TileServer

    monkeypatch.setenv("RISKROUTE_CACHE_DIR", str(tmp_path / "cache"))
    config = REPO / "configs" / "brooklyn.yaml"
    loaded = (
        "const t = document.querySelectorAll('.leaflet-tile');"
        " const done = document.querySelectorAll('.leaflet-tile-loaded');"
        " return t.length > 0 && t.length == done.length;"
    )
    with TileServer() as server:
        url = f'basemap.source="{server.url}"'
        made = run_quick(config, tmp_path / "t", "json,csv,web", 500, url)
        assert made.exit_code in (0, 1), made.output
        browser.get((tmp_path / "t" / "map.html").as_uri())
        WebDriverWait(browser, 20, poll_frequency=0.05).until(lambda d: d.execute_script(loaded))
        assert server.requests > 0
        assert _errors(browser) == []
        shown = browser.execute_script(
            "const r = window.riskroute; return [r.map.hasLayer(r.layers['basemap tiles']),"
            " document.querySelector('.leaflet-control-attribution').textContent];"
        )
        panel = browser.execute_script(
            "return document.querySelectorAll('.rr-panel')[document.querySelectorAll('.rr-panel')"
            ".length - 1].innerText;"
        )
    assert shown[0] and "tiles: 127.0.0.1" in shown[1], shown
    assert "Basemap tiles from tiles: 127.0.0.1" in panel, panel
    plain = run_quick(config, tmp_path / "n", "json,csv,web", 500)
    assert plain.exit_code in (0, 1), plain.output
    browser.get((tmp_path / "n" / "map.html").as_uri())
    assert browser.execute_script(
        "return [Object.keys(window.riskroute.layers).includes('basemap tiles'),"
        " document.querySelectorAll('.leaflet-tile').length];"
    ) == [False, 0]
