"""The adaptive second-order scalar step against METHOD's fixed implicit-Euler step (V/Q / 200)
on the same frozen flow: t50 and mean age within 2 %, the mass balance still closing."""

from __future__ import annotations

import pytest

from roomflow.mesh.build import PRESETS, build_case
from roomflow.testing.scenes import tiny_room_scene
from roomflow.metrics.compute import configuration_metrics
from roomflow.metrics.results_folder import load_results
from roomflow.solve.solve_case import SolveParams, solve_case

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("scalar")
    build_case(tiny_room_scene(), "occupants", PRESETS["coarse"], root / "case")  # 0.2 m: ~7 k cells
    out = {}
    for name, cap in (("fixed", None), ("adaptive", 0.05)):
        params = SolveParams(iterations=400, scalar_max_dt_time_constants=cap)
        info = solve_case(root / "case", params, root / f"work_{name}", root / f"results_{name}")
        folder = root / f"results_{name}"
        out[name] = info, configuration_metrics(load_results(folder, f"results:{name}")), folder
    return out


def test_adaptive_step_matches_the_fixed_step_t50_and_mean_age(runs):
    (fixed_info, fixed, _), (adaptive_info, adaptive, _) = runs["fixed"], runs["adaptive"]
    assert fixed_info["scalar_time_scheme"] == "Euler" and adaptive_info["scalar_time_scheme"] == "backward"
    assert adaptive_info["scalar_step_count"] * 4 < fixed_info["scalar_step_count"]
    assert adaptive_info["scalar_end_time_s"] == pytest.approx(fixed_info["scalar_end_time_s"])
    for a, f in ((adaptive.monitors[0], fixed.monitors[0]), (adaptive.volume_average, fixed.volume_average)):
        assert a.t50_s == pytest.approx(f.t50_s, rel=0.02)
        assert a.mean_age_s == pytest.approx(f.mean_age_s, rel=0.02)


def test_adaptive_step_mass_balance_closes(runs):
    _, adaptive, _ = runs["adaptive"]
    assert adaptive.mass_balance.integration == "trapezoid"
    assert abs(adaptive.mass_balance.closure_error) < 1e-3 and adaptive.mass_balance.closes


def test_age_field_matches_the_decay_curve_mean_age(runs):
    """The steady age field (unit source) and the integral of C*(t) are the same quantity."""
    for info, metrics, _ in runs.values():
        monitor = metrics.monitors[0]
        assert monitor.age_field_s == pytest.approx(monitor.mean_age_s, rel=0.05)
        assert metrics.room_age_field_s == pytest.approx(metrics.room_mean_age_s, rel=0.05)
        assert info["age_field"]["volume_average_s"] > 0.5 * metrics.nominal_time_constant_s


def test_slices_carry_the_age_and_are_drawn(runs, tmp_path):
    from roomflow.metrics.plots import plot_run

    _, metrics, folder = runs["adaptive"]
    results = load_results(folder, "results:adaptive")
    table = results.slices["horizontal"]
    assert "age_s" in table.columns and table.column("age_s").min() >= 0
    assert table.column("age_s").max() < 10 * metrics.nominal_time_constant_s
    names = {p.name for p in plot_run(results, metrics, tmp_path / "plots")}
    assert {"age_horizontal_occupants.png", "slice_horizontal_occupants.png", "age_vertical_occupants.png"} <= names
