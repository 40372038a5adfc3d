"""The metrics stage on synthetic results folders: mass balance, ventilation figures, report."""

import json
import math

import pytest

from roomflow.core.contracts.job import StageJob
from roomflow.core.errors import InputError
from roomflow.core.execute import execute_job
from roomflow.metrics.compute import configuration_metrics
from roomflow.core.contracts.metrics import MetricsReport
from roomflow.metrics.results_folder import load_results
from roomflow.metrics.synthetic_results import write_results_folder
from roomflow.core.store import open_store


def test_consistent_fixture_closes_and_well_mixed_figures(tmp_path):
    folder = write_results_folder(tmp_path / "r", volume_m3=60.0, supply_flow_m3s=0.2,
                                  monitor_time_constants_s={"m1": 300.0, "m2": 200.0})
    run = configuration_metrics(load_results(folder, "results:empty"))
    assert run.mass_balance.integration == "step_end"
    assert abs(run.mass_balance.closure_error) < 1e-9 and run.mass_balance.closes
    assert run.nominal_time_constant_s == pytest.approx(300.0)
    assert run.air_changes_per_hour == pytest.approx(12.0)
    assert run.room_mean_age_s == pytest.approx(300.0, rel=5e-3)  # fully mixed: <tau> = tau_n
    assert run.air_change_efficiency == pytest.approx(0.5, rel=5e-3)
    assert run.contaminant_removal_effectiveness == pytest.approx(1.0, rel=5e-3)
    assert run.volume_average.t50_s == pytest.approx(math.log(2) * 300.0, rel=5e-3)
    by_id = {m.monitor_id: m for m in run.monitors}
    assert by_id["m2"].t50_s == pytest.approx(200 * math.log(2), abs=1e-3)
    assert by_id["m2"].local_air_change_index == pytest.approx(1.5, rel=1e-3)  # cleaner than average


def test_a_flux_row_at_time_zero_keeps_the_step_end_rule(tmp_path):
    folder = write_results_folder(tmp_path / "r", flux_from_zero=True)
    run = configuration_metrics(load_results(folder, "results:empty"))
    assert run.mass_balance.integration == "step_end"
    assert abs(run.mass_balance.closure_error) < 1e-9


def test_inconsistent_flux_is_flagged(tmp_path):
    folder = write_results_folder(tmp_path / "r", flux_scale=0.97)
    run = configuration_metrics(load_results(folder, "results:empty"))
    assert run.mass_balance.closure_error == pytest.approx(-0.03, abs=1e-6)
    assert not run.mass_balance.closes
    assert any(w.startswith("MASS BALANCE FAILS") for w in run.warnings)


def test_trapezoid_rule_on_sparse_samples_also_closes(tmp_path):
    folder = write_results_folder(tmp_path / "r", dt_s=0.5, end_time_s=600.0)
    results = load_results(folder, "results:empty")
    keep = slice(9, None, 10)  # every 5 s: no longer one sample per solver step
    results.outlet_flux.values = results.outlet_flux.values[keep]
    run = configuration_metrics(results)
    assert run.mass_balance.integration == "trapezoid"
    assert abs(run.mass_balance.closure_error) < 1e-3


def test_missing_or_broken_files_name_the_problem(tmp_path):
    folder = write_results_folder(tmp_path / "r")
    (folder / "outlet_flux.csv").unlink()
    with pytest.raises(InputError, match="outlet_flux.csv is missing"):
        load_results(folder, "results:empty")
    folder = write_results_folder(tmp_path / "s")
    text = (folder / "volume_average.csv").read_text().splitlines()
    text[5] = "4.0,nan"
    (folder / "volume_average.csv").write_text("\n".join(text))
    with pytest.raises(InputError, match="NaN"):
        load_results(folder, "results:empty")


def test_an_empty_slice_is_left_out_with_a_note(tmp_path):
    folder = write_results_folder(tmp_path / "r")
    (folder / "slice_vertical.csv").write_text("x,y,z,Ux,Uy,Uz\n")
    results = load_results(folder, "results:empty")
    assert set(results.slices) == {"horizontal"}
    assert any("slice_vertical.csv is empty" in w for w in configuration_metrics(results).warnings)


def test_stage_writes_metrics_plots_and_report(tmp_path):
    store = open_store(tmp_path / "store")
    empty = write_results_folder(tmp_path / "empty", monitor_time_constants_s={"front": 300.0})
    chairs = write_results_folder(tmp_path / "chairs", configuration="chairs",
                                  monitor_time_constants_s={"front": 330.0}, flux_scale=0.9)
    job = StageJob(job_id="j", run_id="r", stage="metrics", inputs={
        "results:empty": store.put_tree(empty, name="results"), "results:chairs": store.put_tree(chairs, name="results")})
    result = execute_job(job, store, work_root=tmp_path / "work", show_bar=False)
    assert result.ok, result.error
    out = tmp_path / "out"
    report = MetricsReport.model_validate_json(store.materialize(result.outputs["metrics"], out / "m.json").read_text())
    assert list(report.configurations) == ["empty", "chairs"] and report.baseline_configuration == "empty"
    assert not report.mass_balance_ok and report.failures and report.failures[0].startswith("chairs")
    row = next(r for r in report.what_if if r.configuration == "chairs" and r.monitor_id == "front")
    assert row.t50_change_vs_baseline == pytest.approx(0.1, abs=1e-4)
    plots = store.materialize(result.outputs["plots"], out / "plots")
    assert {p.name for p in plots.iterdir()} >= {"decay_empty.png", "decay_chairs.png",
                                                  "slice_horizontal_empty.png", "slice_vertical_chairs.png"}
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in plots.iterdir())
    html = store.materialize(result.outputs["report"], out / "report.html").read_text()
    assert "id='what-if'" in html and html.count("<tr><td>chairs</td>") == 3  # 2 what-if rows + balance row
    assert "FAILS" in html and "data:image/png;base64" in html
    assert json.loads(json.dumps(result.figures))["mass_balance_ok"] is False


def test_stage_without_results_is_an_input_error(tmp_path):
    store = open_store(tmp_path / "store")
    result = execute_job(StageJob(job_id="j", run_id="r", stage="metrics", inputs={}), store,
                         work_root=tmp_path / "work", show_bar=False)
    assert not result.ok and result.error_kind == "input"


def test_the_configurations_slices_share_one_colour_scale(tmp_path, monkeypatch):
    """Age and |U| pictures of two configurations are drawn on one scale per field and plane (each on its
    own range, a 114-240 s slice and a 155-225 s one looked alike while differing by 40 s)."""
    from types import SimpleNamespace

    import numpy as np

    from roomflow.metrics import plots
    from roomflow.metrics.results_folder import Table

    def results(age_low: float, age_high: float, speed: float):
        xyz = np.array([[0, 0, 1.1], [1, 0, 1.1], [0, 1, 1.1], [1, 1, 1.1]], float)
        values = np.column_stack([xyz, np.full(4, speed), np.zeros(4), np.zeros(4), np.linspace(age_low, age_high, 4)])
        table = Table(columns=["x", "y", "z", "Ux", "Uy", "Uz", "age_s"], values=values)
        return SimpleNamespace(slices={"horizontal": table})

    loaded = {"empty": results(155, 225, 0.1), "chairs": results(114, 240, 0.3)}
    ranges = plots.shared_slice_ranges(loaded)
    assert ranges[("horizontal", "age_s")] == (114, 240) and ranges[("horizontal", "speed")] == pytest.approx((0.1, 0.3))
    drawn = []
    monkeypatch.setattr(plots, "plot_decay_curves", lambda results, figures, path: path)
    monkeypatch.setattr(plots, "plot_velocity_slice",
                        lambda table, title, path, field="speed", value_range=None: drawn.append((field, value_range)))
    for name, result in loaded.items():
        plots.plot_run(result, SimpleNamespace(configuration=name), tmp_path / name, ranges)
    assert drawn.count(("age_s", (114, 240))) == 2 and drawn.count(("speed", ranges[("horizontal", "speed")])) == 2
