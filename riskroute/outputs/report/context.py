"""The template's context: every number, table and figure the report prints."""

from __future__ import annotations

import base64
import datetime as _dt
import math
import platform
from pathlib import Path
from typing import Any

import numpy as np

from riskroute.outputs.report.data import ReportData
from riskroute.outputs.report.map_layers import _map_layers, hotspots
from riskroute.outputs.report.operation import (
    MITIGATION_NAMES,
    NO_EVIDENCE,
    mitigation_claims,
    operation_rows,
)
from riskroute.references import REFERENCES

MODE_TITLES = {
    "ballistic": "ballistic fall (loss of lift)",
    "glide": "straight glide (loss of thrust)",
    "parachute": "parachute descent (flight termination)",
}

# ==================================================================================== formatting
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def sci(x: Any, digits: int = 3) -> str:
    """A number for people: 4.72 × 10⁻⁷ for small/large values, 12.3 otherwise."""
    if x is None:
        return "—"
    x = float(x)
    if not math.isfinite(x):
        return "—" if math.isnan(x) else ("∞" if x > 0 else "−∞")
    if x == 0:
        return "0"
    exponent = math.floor(math.log10(abs(x)))
    if -3 <= exponent < 5:
        return f"{x:,.{max(digits - 1 - exponent, 0)}f}" if exponent < digits else f"{x:,.0f}"
    mantissa = x / 10**exponent
    text = f"{mantissa:.{digits - 1}f}"
    if text.startswith("10"):
        mantissa, exponent = mantissa / 10, exponent + 1
        text = f"{mantissa:.{digits - 1}f}"
    return f"{text} × 10{str(exponent).translate(_SUPERSCRIPT)}"


def _duration(seconds: float) -> str:
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min {secs:02d} s" if hours else f"{minutes} min {secs:02d} s"


def _flatten(value: Any, prefix: str = "") -> list[tuple[str, str]]:
    """Dotted keys and display values of a nested dict."""
    rows: list[tuple[str, str]] = []
    if isinstance(value, dict):
        for key, item in value.items():
            rows.extend(_flatten(item, f"{prefix}.{key}" if prefix else str(key)))
    elif isinstance(value, (list, tuple)) and not any(isinstance(v, (dict, list)) for v in value):
        rows.append((prefix, ", ".join(_show(v) for v in value) if value else "[]"))
    elif isinstance(value, (list, tuple)):
        for k, item in enumerate(value):
            rows.extend(_flatten(item, f"{prefix}[{k}]"))
    else:
        rows.append((prefix, _show(value)))
    return rows


def _show(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _png_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _report_versions(summary: dict) -> dict[str, str]:
    import jinja2
    import matplotlib

    versions = dict(summary.get("software", {}))
    versions["matplotlib (report)"] = matplotlib.__version__
    versions["Jinja2 (report)"] = jinja2.__version__
    weasyprint = _installed_version("weasyprint")
    if weasyprint is not None:
        # the installed version, read without importing it (an import, which loads Pango and
        # its fonts, took 0.9 s of an HTML report that never uses it); the PDF writer checks
        # that it runs (pdf_available)
        versions["WeasyPrint (PDF)"] = weasyprint
    return versions


def _installed_version(distribution: str) -> str | None:
    from importlib import metadata

    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


# ==================================================================================== context
def build_context(data: ReportData) -> dict[str, Any]:
    """Everything the template prints, with the figures rendered as PNG data URIs."""
    from riskroute.outputs.report import figures as figs
    from riskroute.sora.igrc import (
        SORA_CONTROLLED_GROUND_AREA_ROW,
        SORA_DENSITY_BANDS,
        SORA_GRC_TABLE,
        SORA_SIZE_COLUMNS,
    )

    summary = data.summary
    target = float(summary["target_fatalities_per_flight_hour"])
    rate = float(summary["fatalities_per_flight_hour"])
    low, high = summary["fatalities_per_flight_hour_ci95"]
    sora = data.sora
    hot = hotspots(data)
    layers = _map_layers(data, hot)
    s = data.samples
    figures = {
        "map": _png_uri(figs.map_figure(layers, target)),
        "profile": _png_uri(
            figs.risk_profile_figure(
                s["distance_m"],
                s["fatality_rate_per_hour"],
                s["population_density_per_km2"],
                target,
                rate,
                [(r["start_m"], r["end_m"], f"#{r['rank']}") for r in hot["rows"][:3]],
            )
        ),
    }
    if "terrain_elevation_m" in s:
        figures["terrain"] = _png_uri(
            figs.terrain_profile_figure(
                s["distance_m"],
                s["terrain_elevation_m"],
                s["height_above_ground_m"],
                s["mean_fall_height_m"],
            )
        )
    week = summary.get("by_departure_hour")
    if week:
        figures["week"] = _png_uri(figs.week_heatmap_figure(week, target))
    if data.models is None:
        raise ValueError(
            "the report's impact models were not computed "
            "(riskroute.pipeline.report.with_report_models)"
        )
    models = []
    for sample, model in zip(data.representative, data.models["impacts"]):
        title = (
            f"{sample['role']}: {sample['distance_m'] / 1000:.2f} km along the route, "
            f"{sample['altitude_m']:.0f} m AGL, {sample['speed_mps']:.1f} m/s"
        )
        png = figs.impact_model_figure(
            title,
            model["draws"].distance,
            model["fits"],
            model["east"],
            model["north"],
            sample["course_deg"],
            model["wind_towards_deg"],
            model["wind_label"],
        )
        models.append(
            {
                "sample": sample,
                "model": model,
                "figure": _png_uri(png),
                "fits": model["fits"].as_dict(),
                "summary": model["summary"],
            }
        )
    descriptions = {m["mode"]: m for m in summary.get("models", {}).get("modes", [])}
    contributions = list(summary.get("modes", []))
    mode_sections = []
    worst = data.representative[0] if data.representative else None
    for entry in contributions:
        if entry["mode"] == "ballistic" or worst is None or entry["mode"] not in descriptions:
            continue
        model = data.models["modes"][entry["mode"]]
        title = (
            f"{MODE_TITLES[entry['mode']]} at the {worst['role']}: "
            f"{worst['distance_m'] / 1000:.2f} km along the route, "
            f"{worst['altitude_m']:.0f} m AGL, {worst['speed_mps']:.1f} m/s"
        )
        figure = None
        if model["fits"] is not None:
            wind = models[0]["model"]
            figure = _png_uri(
                figs.impact_model_figure(
                    title,
                    model["distance"],
                    model["fits"],
                    model["east"],
                    model["north"],
                    worst["course_deg"],
                    wind["wind_towards_deg"],
                    wind["wind_label"],
                )
            )
        mode_sections.append(
            {
                "entry": entry,
                "description": descriptions[entry["mode"]],
                "title": MODE_TITLES[entry["mode"]],
                "sample": worst,
                "model": model,
                "figure": figure,
                "fits": model["fits"].as_dict() if model["fits"] is not None else None,
                "summary": model["summary"],
            }
        )
    has_ballistic = (
        any(entry["mode"] == "ballistic" for entry in contributions) or not contributions
    )
    flown = summary.get("flown") or {}
    config_rows = [
        (key, value + _unused_default(key, flown)) for key, value in _flatten(data.config)
    ]
    model_rows = _flatten(summary.get("models", {}))
    inputs = summary.get("inputs", {})
    sora_table = {
        "columns": ["≤ {:g} m<br>≤ {:g} m/s".format(*c) for c in SORA_SIZE_COLUMNS],
        "rows": [("controlled ground area", list(SORA_CONTROLLED_GROUND_AREA_ROW), False)]
        + [
            (label, list(values), k == sora["row"])
            for k, ((_, label), values) in enumerate(zip(SORA_DENSITY_BANDS, SORA_GRC_TABLE))
        ],
    }
    sora_context = _sora_context(data, rate, target) if data.sora_case else None
    if sora_context is not None:
        figures["sora_volumes"] = _png_uri(
            figs.sora_volumes_figure(data.sora_case["rings"], s["lon"], s["lat"])  # type: ignore[index]
        )
    context = {
        "sora_case": sora_context,
        "s": summary,
        "rate": rate,
        "low": low,
        "high": high,
        "target": target,
        "ratio": rate / target,
        "verdict": summary["verdict"],
        "flight_time": _duration(float(summary["flight_time_s"])),
        "sora": sora,
        "sora_table": sora_table,
        "hot": hot,
        "figures": figures,
        "models": models if has_ballistic else [],
        "contributions": contributions,
        "mode_sections": mode_sections,
        "mode_titles": MODE_TITLES,
        "config_rows": config_rows,
        "model_rows": model_rows,
        "inputs": inputs,
        "input_files": data.input_files,
        "source": data.source,
        "config_path": data.config_path,
        "versions": _report_versions(summary),
        "generated": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "platform": platform.platform(terse=True),
        "sci": sci,
        "impact_model_draws": len(data.wind_draws["east_mps"]),
        "spacing": float(data.config["route"]["sample_spacing_m"]),
        "robustness": data.robustness,
        "sheltering": _sheltering(summary),
        "by_time": summary.get("population_by_time"),
        "disc_error": summary.get("discretisation_error_per_flight_hour"),
        "flown": flown,
        "popfig": summary.get("population"),
        "population_source": population_source(data),
        "station": wind_station(data),
        "warnings": summary.get("warnings") or [],
        "risk_map": risk_map_page(data),
        "web_map": data.web_map,
        "operation": operation_rows(data.config),
        "claims": mitigation_claims(data.config, [m["mode"] for m in summary.get("modes", [])]),
        "no_evidence": NO_EVIDENCE,
        "gate_failures": summary.get("gate_failures", []),
        "references": REFERENCES,
    }
    context["chapters"] = chapters(context)
    context["ch"] = {key: number for number, key, _ in context["chapters"]}
    context["chapter_titles"] = {key: title for _, key, title in context["chapters"]}
    return context


#: the report's chapters in order: (id, title, the context key that must be set, or None)
CHAPTERS = (
    ("verdict", "Operation and verdict", None),
    ("map", "Route, population and risk", None),
    ("hotspots", "Hotspots", None),
    ("impact-model", "Impact model at representative samples", None),
    ("sora", "SORA 2.5 ground-risk case", "sora_case"),
    ("risk-map", "Risk map of the area", "risk_map"),
    ("robustness", "Robustness of the verdict", "robustness"),
    ("assumptions", "Assumptions, data and method", None),
    ("references", "References", None),
)


def chapters(context: dict[str, Any]) -> list[tuple[int, str, str]]:
    """The chapters this report has, numbered 1, 2, … in order: (number, id, title).

    A chapter whose context key is empty (no ``sora`` or ``map`` section, no sensitivity
    analysis) is left out and the next one takes its number: nothing is numbered by hand.
    """
    present = [(key, title) for key, title, needs in CHAPTERS if needs is None or context[needs]]
    return [(number, key, title) for number, (key, title) in enumerate(present, start=1)]


#: a wind station farther than this from the route is not local [km]
LOCAL_STATION_KM = 50.0


def _unused_default(key: str, flown: dict[str, Any]) -> str:
    """`` (not used: …)`` for a route default that the route file overrode everywhere."""
    name = {"route.altitude_m": "altitude_m", "route.speed_mps": "speed_mps"}.get(key)
    source = flown[name]["source"] if name is not None and name in flown else ""
    if source.startswith("the log's times"):  # riskroute.route.speeds.LOG_SPEED_SOURCE
        return " (not used: the speeds come from the log's times; see 'flown' in section 1)"
    if source != "route file":
        return ""
    return " (not used: the route file gives every waypoint's value; see 'flown' in section 1)"


def population_source(data: ReportData) -> dict[str, Any]:
    """Where the population comes from and what it counts: the config's population.source and
    population.description, else the raster's own metadata (docs/model.md §9.4)."""
    declared = (data.summary.get("inputs", {}).get("population") or {}).get("declared") or {}
    config = data.config.get("population", {})
    source = config.get("source") or declared.get("source")
    description = config.get("description") or " · ".join(
        part for part in (declared.get("counts"), declared.get("year")) if part
    )
    text = f"{source or ''} {description or ''} {declared.get('description') or ''}".lower()
    return {
        "source": source,
        "description": description or declared.get("description"),
        "from": "the config"
        if config.get("source") or config.get("description")
        else "the raster's metadata"
        if source or description
        else None,
        "residents_only": "resident" in text or "census" in text,
        "declared_units": declared.get("units_text"),
        "declared_where": declared.get("units_where"),
    }


def wind_station(data: ReportData) -> dict[str, Any] | None:
    """The wind climatology's station and its distance from the route, or None without
    observations; ``{"unknown": True}`` when the config does not say where it is."""
    import pyproj

    wind = data.config.get("wind", {})
    if wind.get("model") != "observations":
        return None
    station = wind.get("station")
    if not station:
        return {"unknown": True}
    s = data.samples
    n = s["lon"].size
    _, _, distance = pyproj.Geod(ellps="WGS84").inv(
        np.full(n, float(station["lon"])), np.full(n, float(station["lat"])), s["lon"], s["lat"]
    )
    km = float(np.min(distance)) / 1000.0
    return {
        "unknown": False,
        "name": station["name"],
        "lon": float(station["lon"]),
        "lat": float(station["lat"]),
        "distance_km": km,
        "local": km <= LOCAL_STATION_KM,
    }


def risk_map_page(data: ReportData) -> dict[str, Any] | None:
    """The optional map page: when the config has a ``map`` section, the quicklook and summary
    that ``riskroute map`` wrote into the run's output folder (``--out``, else the config's
    output.dir), or a note that it has not run.

    Returns None without a ``map`` section.
    """
    import json

    if not isinstance(data.config.get("map"), dict):
        return None
    folder = data.output_dir or (
        Path(data.config_path).parent / str(data.config.get("output", {}).get("dir", "."))
    )
    png, summary_file = folder / "risk_map.png", folder / "map_summary.json"
    if not (png.is_file() and summary_file.is_file()):
        return {"missing": True, "folder": str(folder), "config": data.config_path}
    try:
        summary = json.loads(summary_file.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {"missing": True, "folder": str(folder), "config": data.config_path}
    return {
        "missing": False,
        "figure": _png_uri(png.read_bytes()),
        "summary": summary,
        "stale": summary.get("config_sha256") != data.summary.get("config_sha256"),
    }


def _sheltering(summary: dict) -> str:
    """The sheltering used, in words (the SORA section states it)."""
    fatality = summary.get("models", {}).get("harm", {}).get("fatality", {})
    per_cell = summary.get("sheltering")
    if per_cell is not None:
        nodes = ", ".join(f"{v:g}" for v in per_cell.get("shelter_nodes") or [])
        fill = per_cell.get("nodata_fill")
        return (
            f"per cell, from the shelter raster {per_cell['file']} (p_s looked up at every impact "
            f"point; the harm tabulated at p_s = {nodes}"
            + (f"; its nodata cells take p_s = {fill:g}" if fill is not None else "")
            + ")"
            + _shelter_source(per_cell.get("provenance") or {})
        )
    if "shelter" in fatality:
        return f"constant, p_s = {fatality['shelter']:g} everywhere (harm.fatality.shelter)"
    return "not used by the fatality model (fixed probability)"


def _shelter_source(source: dict) -> str:
    """Where the shelter raster's data come from, when its tags say (``ground shelter``)."""
    if not source.get("source"):
        return ""
    date = source.get("extract_date")
    parts = [f"; made from {source['source']}"]
    if date:
        parts.append(
            f", extract of {date} ({source.get('extract_date_from', 'date of unknown origin')})"
        )
    for key in ("licence", "attribution"):
        if source.get(key):
            parts.append(f", {source[key]}")
    if source.get("model"):
        parts.append(
            f"; {source['model']}: between the two nodes a cell's harm is the mixture of open "
            "ground's and the roofs' by its building cover"
        )
    return "".join(parts)


def _sora_context(data: ReportData, rate: float, target: float) -> dict[str, Any]:
    """The SORA chapter: the tables with the cells used, the ladder, SAIL and the cross-check."""
    from riskroute.sora import (
        CONTAINMENT_COLUMNS,
        CONTAINMENT_TABLES,
        MITIGATION_CREDITS,
        SAIL_LABELS,
        SAIL_TABLE,
        SORA_CONTROLLED_GROUND_AREA_ROW,
        SORA_DENSITY_BANDS,
        SORA_GRC_TABLE,
        SORA_SIZE_COLUMNS,
    )
    from riskroute.sora.assess import grc_event_bound

    case = data.sora_case or {}
    sm, dt = case["summary"], case["detail"]
    column, row = dt["column_index"], dt["row_index"]
    igrc_table = {
        "columns": ["≤ {:g} m<br>≤ {:g} m/s".format(*c) for c in SORA_SIZE_COLUMNS],
        "column": column,
        "rows": [("controlled ground area", list(SORA_CONTROLLED_GROUND_AREA_ROW), False)]
        + [
            (label, list(values), k == row)
            for k, ((_, label), values) in enumerate(zip(SORA_DENSITY_BANDS, SORA_GRC_TABLE))
        ],
    }
    names = MITIGATION_NAMES
    chosen = sm["mitigations"]
    mitigation_rows = [
        (
            names[m],
            [("n/a" if c is None else f"−{c}") for c in MITIGATION_CREDITS[m]],
            ["low", "medium", "high"].index(chosen[m]) if chosen[m] != "none" else None,
        )
        for m in MITIGATION_CREDITS
    ]
    ladder = dt["ladder"]
    arc = sm["air_risk_class"]
    final = sm["final_grc"]
    sail_row = None if final is None or final > 7 else max(0, final - 2)
    sail_table = {
        "rows": [
            ("≤ 2" if k == 0 else str(k + 2), [SAIL_LABELS[v - 1] for v in values], k == sail_row)
            for k, values in enumerate(SAIL_TABLE)
        ],
        "column": "abcd".index(arc),
    }
    containment = dt["containment"]
    containment_table = None
    if containment is not None and containment["table"] is not None:
        t = containment["table"]
        containment_table = {
            "number": t,
            "columns": [
                ("any density" if math.isinf(bound) else f"< {bound:,.0f} /km²")
                + ", "
                + {3: "any assembly", 2: "assemblies ≤ 400k", 1: "assemblies < 40k"}[allowed]
                for bound, allowed in CONTAINMENT_COLUMNS[t]
            ],
            "rows": [
                (
                    SAIL_LABELS[k],
                    [("X" if v is None else v) for v in values],
                    k == containment["row"],
                )
                for k, values in enumerate(CONTAINMENT_TABLES[t])
            ],
            "column": containment["column"],
        }
    event_rate = float(data.summary["event_rate_per_flight_hour"])
    per_event = rate / event_rate if event_rate > 0 else 0.0
    implied = max(1, math.ceil(math.log10(per_event) + 6 - 1e-12)) if per_event > 0 else 1
    cross = {
        "per_event": per_event,
        "implied_grc": implied,
        "final_bound_per_event": None if final is None else grc_event_bound(final),
        "final_bound_per_hour": None if final is None else grc_event_bound(final) * event_rate,
        "verdict": data.summary["verdict"],
    }
    if final is None:
        cross["agreement"] = "the qualitative chain leaves the specific category"
    elif implied == final:
        cross["agreement"] = "agree"
    else:
        cross["agreement"] = (
            f"disagree: riskroute's rate corresponds to GRC {implied}, "
            f"{abs(implied - final)} class{'es' if abs(implied - final) > 1 else ''} "
            f"{'below' if implied < final else 'above'} the final GRC {final}"
        )
    return {
        "s": sm,
        "d": dt,
        "igrc_table": igrc_table,
        "mitigation_rows": mitigation_rows,
        "ladder": ladder,
        "sail_table": sail_table,
        "containment_table": containment_table,
        "cross": cross,
        "rate": rate,
        "target": target,
    }
