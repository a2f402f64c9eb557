"""The report's software table names WeasyPrint's version without importing it."""

from __future__ import annotations

import sys
from importlib import metadata

import pytest

from riskroute.outputs.report.context import _report_versions


def test_weasyprint_is_listed_from_its_metadata_not_imported(monkeypatch):
    """With ``import weasyprint`` made impossible the HTML report still lists the installed
    version: it is read from the distribution's metadata (importing it loads Pango and its
    fonts: 0.9 s of an HTML report that does not use it)."""
    try:
        installed = metadata.version("weasyprint")
    except metadata.PackageNotFoundError:
        pytest.skip("WeasyPrint is not installed (riskroute[pdf])")
    monkeypatch.setitem(sys.modules, "weasyprint", None)  # any import of it now fails
    versions = _report_versions({"software": {"riskroute": "0"}})
    assert versions["WeasyPrint (PDF)"] == installed
    assert versions["riskroute"] == "0" and "matplotlib (report)" in versions


def test_no_weasyprint_row_without_the_distribution(monkeypatch):
    from riskroute.outputs.report import context

    monkeypatch.setattr(context, "_installed_version", lambda name: None)
    assert "WeasyPrint (PDF)" not in _report_versions({})
