"""looming.simulate: the CLI's trace.csv and summary.json as arrays and dicts."""

import json

import numpy as np
import pytest

import looming
from conftest import cli_error, numbers, read_csv_columns

TEXT_COLUMNS = {"run", "phase"}


def assert_same_as_cli(result, out_dir):
    summary = json.loads((out_dir / "summary.json").read_text())
    assert result["scenario"] == summary["scenario"]
    assert result["description"] == summary["description"]
    assert [run["summary"] for run in result["runs"]] == summary["runs"]
    trace = read_csv_columns((out_dir / "trace.csv").read_text())
    for run in result["runs"]:
        rows = [k for k, name in enumerate(trace["run"]) if name == run["name"]]
        assert list(run["trace"]) == [c for c in trace if c != "run"]
        for column, values in run["trace"].items():
            cells = [trace[column][k] for k in rows]
            if column in TEXT_COLUMNS:
                assert values.tolist() == cells
            else:
                assert np.array_equal(values, numbers(cells), equal_nan=True), column


@pytest.mark.parametrize("name", ["fig3", "fig5", "fig8"])
def test_builtin_scenarios_equal_the_cli(cli, tmp_path, name):
    cli("simulate", name, "-o", tmp_path / name)
    result = looming.simulate(name)
    assert_same_as_cli(result, tmp_path / name)
    run = result["runs"][0]
    assert run["name"] == run["summary"]["name"]
    assert len(run["trace"]["t"]) == run["summary"]["samples"]


def test_a_toml_file_and_its_text_give_the_same_runs(cli, tmp_path):
    path = looming_scenarios() / "fig5.toml"
    text = path.read_text()
    from_file = looming.simulate(str(path))
    from_text = looming.simulate(text)
    assert from_file["runs"][0]["summary"] == from_text["runs"][0]["summary"]
    cli("simulate", path, "-o", tmp_path / "fig5")
    assert_same_as_cli(from_text, tmp_path / "fig5")


def test_the_fig8_camera_loop_lands_softly():
    run = looming.simulate("fig8")["runs"][0]
    summary, trace = run["summary"], run["trace"]
    assert summary["touchdown_speed_mps"] is not None and summary["touchdown_speed_mps"] <= 0.3
    # The camera measured in flight; its missing samples are NaN, not zeros.
    measured = trace["divergence_measured"]
    assert np.isfinite(measured).any()
    assert not np.any(measured == 0.0)


def test_errors_have_the_cli_messages(cli, tmp_path):
    expected = cli_error(cli("simulate", "fig42", "-o", tmp_path / "x", check=False))
    with pytest.raises(looming.InvalidInputError) as error:
        looming.simulate("fig42")
    assert str(error.value) == expected
    assert "fig3, fig5" in expected
    with pytest.raises(looming.InvalidInputError, match="scenario TOML text"):
        looming.simulate("name = ")


def looming_scenarios():
    from conftest import REPO

    return REPO / "scenarios"
