"""``riskroute init``: the commented starter config."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from riskroute.cli import main
from riskroute.config import starter_config_text

from helpers import REPO, invoke


def cli(*args: str):
    return invoke(args)


def test_init_writes_the_starter_and_refuses_to_overwrite(tmp_path, monkeypatch):
    runner = CliRunner()
    monkeypatch.chdir(tmp_path)
    first = runner.invoke(main, ["init"])
    assert first.exit_code == 0, first.output
    written = Path("configs/my_flight.yaml")
    assert written.read_text() == starter_config_text()
    written.write_text("# edited\n")
    again = runner.invoke(main, ["init"])
    assert again.exit_code == 2
    assert "already exists" in again.output and "--force" in again.output
    assert len(again.output.strip().splitlines()) == 1
    assert written.read_text() == "# edited\n"  # untouched
    forced = runner.invoke(main, ["init", "--force"])
    assert forced.exit_code == 0
    assert written.read_text() == starter_config_text()
    folder = runner.invoke(main, ["init", "configs"])
    assert folder.exit_code == 2 and "folder" in folder.output


def test_init_to_stdout():
    result = cli("init", "-")
    assert result.exit_code == 0
    assert result.output == starter_config_text()


def test_starter_in_configs_passes_check_validate_only(tmp_path):
    # A copy of the repository's layout: configs/ next to sample_routes/ and data/.
    for folder in ("sample_routes", "data"):
        (tmp_path / folder).symlink_to(REPO / folder)
    config = tmp_path / "configs" / "survey.yaml"
    assert cli("init", str(config)).exit_code == 0
    result = cli("check", str(config), "--validate-only")
    assert result.exit_code == 0, result.output
    assert result.output.startswith("VALID")
    assert not (tmp_path / "out").exists()  # validate-only writes nothing


def test_starter_is_neutral(tmp_path):
    """Issue 10: name and output folder from the file's name, preset speeds as comments, formats
    a report can be made from, and a path with a space quoted in the suggested command."""
    for folder in ("sample_routes", "data"):
        (tmp_path / folder).symlink_to(REPO / folder)
    config = tmp_path / "configs" / "harbour survey.yaml"
    result = cli("init", str(config))
    assert result.exit_code == 0, result.output
    assert f"riskroute check '{config}' --validate-only" in result.output
    from riskroute.config import load_config

    loaded = load_config(config)
    assert loaded.study_name == "harbour survey"
    assert loaded.output_dir == tmp_path / "configs" / "out" / "harbour survey"
    assert loaded.event.horizontal_speed_std_mps is None  # the preset's
    assert loaded.event.vertical_speed_mps is None
    assert {"json", "csv", "geojson", "geotiff"} <= set(loaded.output.formats)
    switched = load_config(config, ("aircraft.preset=phantom4",))
    assert abs(switched.aircraft_spec().vertical_speed.std - 2**0.5) < 1e-12  # the new preset's
    assert "harbour survey" in config.read_text()
    assert "Brooklyn" not in config.read_text()
