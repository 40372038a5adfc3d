"""Turbulence-model sensitivity: the t50 spread arithmetic, and the real chain on a tiny room."""

from __future__ import annotations

import json

import pytest

from roomflow.metrics.compute import configuration_metrics, what_if_table
from roomflow.core.contracts.metrics import MetricsReport
from roomflow.metrics.results_folder import load_results
from roomflow.metrics.synthetic_results import write_results_folder
from roomflow.solve.validate_turbulence import t50_spreads, turbulence_sensitivity


def test_t50_spread_across_models(tmp_path):
    runs = {}
    for model, tau in (("kEpsilon", 300.0), ("realizableKE", 330.0), ("kOmegaSST", 270.0)):
        folder = write_results_folder(tmp_path / model, configuration=model, monitor_time_constants_s={"m1": tau})
        runs[model] = configuration_metrics(load_results(folder, f"results:{model}"))
    report = MetricsReport(tail_method="-", baseline_configuration="kEpsilon", configurations=runs,
                           what_if=what_if_table(runs, "kEpsilon"), mass_balance_ok=True)
    spread = {s.monitor_id: s for s in t50_spreads(report)}["m1"]
    assert spread.t50_min_s == pytest.approx(270 * 0.6931, rel=1e-3)
    assert spread.t50_max_s == pytest.approx(330 * 0.6931, rel=1e-3)
    assert spread.t50_relative_spread == pytest.approx(60 / 300, rel=1e-3)


@pytest.mark.slow
def test_tiny_room_through_mesh_solve_metrics(tmp_path):
    from roomflow.testing.scenes import tiny_room_scene

    scene_path = tmp_path / "scene.json"
    scene_path.write_text(tiny_room_scene().model_dump_json())
    summary = turbulence_sensitivity(scene_path, tmp_path / "out", "empty", ("kEpsilon", "kOmegaSST"),
                                     {"preset": "coarse", "base_cell_m": 0.125},
                                     {"iterations": 30, "scalar_end_time_s": 30.0, "scalar_dt_s": 2.0})
    assert summary.models == ["kEpsilon", "kOmegaSST"] and summary.cells and summary.cells < 20_000
    volume = {s.monitor_id: s for s in summary.spreads}["volume"]
    assert set(volume.t50_s) == {"kEpsilon", "kOmegaSST"}
    saved = json.loads((tmp_path / "out/turbulence_sensitivity.json").read_text())
    assert saved["models"] == ["kEpsilon", "kOmegaSST"]
    assert "id='what-if'" in (tmp_path / "out/report.html").read_text()
    assert set(summary.wall_seconds) == {"mesh", "solve_kEpsilon", "solve_kOmegaSST", "metrics"}
