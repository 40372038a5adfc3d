"""The report's headline: per configuration t50, mean age, ACH, ACE, flows to 3 significant figures
with units, % against the baseline, and red marks for a non-converged solve or an off-design flow."""

from __future__ import annotations

import json
import re

from roomflow.core.contracts.metrics import MetricsReport
from roomflow.core.headline import headlines, sig3
from roomflow.metrics.compute import configuration_metrics, what_if_table
from roomflow.metrics.report_html import render_report
from roomflow.metrics.results_folder import load_results
from roomflow.metrics.synthetic_results import write_results_folder

RECORD = {"converged": True, "iterations": 412, "iteration_cap": 1000, "reason": "settled", "final_residuals": {},
          "tolerance": 1e-4, "pressure_tolerance": 1e-3, "monitor_change_limit": 0.01, "monitor_window": 100}


def _run(tmp_path, name, flow, converged, imposed):
    folder = write_results_folder(tmp_path / name, configuration=name, supply_flow_m3s=flow, end_time_s=1500.0,
                                  flux_from_zero=True)
    info = json.loads((folder / "case_info.json").read_text())
    info["convergence"] = dict(RECORD, converged=converged, reason="settled" if converged else
                               "iteration cap 1000 reached: p=0.004>0.001")
    info["vents"] = [{"id": "supply_a", "kind": "supply", "design_flow_m3s": 0.2, "imposed_flow_m3s": imposed,
                      "nominal_area_m2": 0.36, "meshed_area_m2": 0.35}]
    (folder / "case_info.json").write_text(json.dumps(info))
    return configuration_metrics(load_results(folder, f"results:{name}"))


def _report(tmp_path):
    runs = {"empty": _run(tmp_path, "empty", 0.2, True, 0.2), "chairs": _run(tmp_path, "chairs", 0.16, False, 0.16)}
    return MetricsReport(tail_method="x", baseline_configuration="empty", configurations=runs,
                         what_if=what_if_table(runs, "empty"), mass_balance_ok=True)


def test_sig3_rounds_to_three_significant_figures():
    assert [sig3(v, "s") for v in (0.63629, 45.0, 44.38, 1234.5, 130.4)] == \
        ["0.636 s", "45.0 s", "44.4 s", "1230 s", "130 s"]
    assert sig3(None, "s") == "-"


def test_headline_figures_changes_and_marks(tmp_path):
    report = _report(tmp_path)
    empty, chairs = headlines(report)
    assert empty.trustworthy and not chairs.trustworthy
    assert empty.figures["ACH"] == "12.0 1/h"  # 3600 x 0.2 / 60
    assert empty.figures["supply flow (imposed / design)"] == "200 / 200 L/s"
    t50_empty = report.configurations["empty"].volume_average.t50_s
    t50_chairs = report.configurations["chairs"].volume_average.t50_s
    assert chairs.changes["t50 room average"] == f"{100 * (t50_chairs / t50_empty - 1):+.1f} %"
    assert chairs.changes["t50 room average"].startswith("+")  # less air, slower clearance
    marks = {m.name: m for m in chairs.marks}
    assert marks["converged"].ok is False and "NOT CONVERGED" in marks["converged"].text
    assert marks["flow check"].ok is False  # 160 of 200 L/s design
    assert marks["GCI"].ok is None and "none computed" in marks["GCI"].text


def test_report_html_opens_with_the_headline_and_marks_red(tmp_path):
    page = render_report(_report(tmp_path), [])
    assert page.index("id='headline'") < page.index("id='what-if'")
    row = re.search(r"<tr class='untrusted'><td>chairs</td>.*?</tr>", page).group(0)
    assert "mark-bad" in row and "NOT CONVERGED" in row
    assert "<tr><td>empty</td>" in page  # the converged baseline is not flagged


def test_a_gci_param_reaches_the_headline(tmp_path):
    """metrics param gci_t50 (from `roomflow validate mesh`, via the run config's mesh_convergence)."""
    from roomflow.testing.stages import run_stage

    folder = write_results_folder(tmp_path / "empty", configuration="empty", end_time_s=1500.0, flux_from_zero=True)
    outputs = run_stage("metrics", {"results:empty": folder}, tmp_path / "work", gci_t50={"empty": 0.031})
    report = MetricsReport.model_validate_json(outputs["metrics"].read_text())
    assert report.configurations["empty"].gci_t50 == 0.031
    grid = {m.name: m for m in headlines(report)[0].marks}["GCI"]
    assert grid.ok is True and grid.text == "GCI on t50 3.1 %"


def test_a_time_averaged_solve_is_marked_as_such_not_converged(tmp_path):
    folder = write_results_folder(tmp_path / "chairs", configuration="chairs", supply_flow_m3s=0.2, end_time_s=1500.0,
                                  flux_from_zero=True)
    info = json.loads((folder / "case_info.json").read_text())
    info["convergence"] = dict(RECORD, converged=False, iterations=1000, status="time-averaged", averaged_iterations=300,
                               average_monitor_change={"m1": 0.04}, average_monitor_change_limit=0.1,
                               reason="time-averaged over iterations 701-1000 (300): ...")
    (folder / "case_info.json").write_text(json.dumps(info))
    run = configuration_metrics(load_results(folder, "results:chairs"))
    assert any(w.startswith("TIME-AVERAGED") for w in run.warnings)
    assert not any(w.startswith("NOT CONVERGED") for w in run.warnings)
    report = MetricsReport(tail_method="x", baseline_configuration="chairs", configurations={"chairs": run},
                           what_if=what_if_table({"chairs": run}, "chairs"), mass_balance_ok=True)
    mark = {m.name: m for m in headlines(report)[0].marks}["converged"]
    assert mark.ok is True and "time-averaged over 300 iterations" in mark.text and "4 %" in mark.text
