"""The report's impact models are fitted only for a run whose report is written."""

from __future__ import annotations

import pytest

from riskroute.config import load_config
from riskroute.pipeline import run_config

from helpers import REPO

CONFIG = REPO / "configs" / "brooklyn.yaml"
SETS = ["simulation.draws=200", "output.formats=[json, html]"]


def test_a_run_with_a_report_fits_its_models_unless_told_not_to():
    config = load_config(CONFIG, SETS)
    assert run_config(config).report_models is not None
    assert run_config(config, report_models=False).report_models is None
    plain = load_config(CONFIG, ["simulation.draws=200", "output.formats=[json]"])
    assert run_config(plain).report_models is None


def test_check_and_sensitivity_evaluations_fit_no_report_models(monkeypatch):
    """`check` without outputs and the sensitivity's whole-run evaluations (Jacksboro's terrain
    makes it one) never fit them, though the configs ask for a report."""
    import riskroute.pipeline.report as report
    from riskroute.sensitivity.evaluator import Evaluator
    from riskroute.validation import check_config

    def refuse(outcome):
        raise AssertionError("the report's impact models were fitted")

    monkeypatch.setattr(report, "outcome_report_models", refuse)
    result = check_config(CONFIG, SETS)
    assert result.status in ("pass", "fail"), result.message
    jacksboro = load_config(REPO / "configs" / "jacksboro_terrain.yaml", ["simulation.draws=200"])
    assert "html" in jacksboro.output.formats
    with Evaluator(jacksboro) as evaluator:
        assert evaluator.evaluate({"harm.fatality.shelter": 0.3}).fatalities_per_flight_hour > 0
    with pytest.raises(AssertionError, match="fitted"):  # the guard has teeth
        run_config(load_config(CONFIG, SETS))
