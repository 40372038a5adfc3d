"""The adaptive second-order scalar step against METHOD's fixed implicit-Euler step (V/Q / 200)
on the same frozen flow: t50 and mean age within 2 %, the mass balance still closing."""

from __future__ import annotations

import pytest

from roomflow.mesh.build import PRESETS, build_case
from roomflow.mesh.sample_scenes import tiny_room_scene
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
        out[name] = info, configuration_metrics(load_results(root / f"results_{name}", f"results:{name}"))
    return out


def test_adaptive_step_matches_the_fixed_step_t50_and_mean_age(runs):
    (fixed_info, fixed), (adaptive_info, adaptive) = runs["fixed"], runs["adaptive"]
    assert fixed_info["scalar_time_scheme"] == "Euler" and adaptive_info["scalar_time_scheme"] == "backward"
    assert adaptive_info["scalar_step_count"] * 4 < fixed_info["scalar_step_count"]
    assert adaptive_info["scalar_end_time_s"] == pytest.approx(fixed_info["scalar_end_time_s"])
    for a, f in ((adaptive.monitors[0], fixed.monitors[0]), (adaptive.volume_average, fixed.volume_average)):
        assert a.t50_s == pytest.approx(f.t50_s, rel=0.02)
        assert a.mean_age_s == pytest.approx(f.mean_age_s, rel=0.02)


def test_adaptive_step_mass_balance_closes(runs):
    _, adaptive = runs["adaptive"]
    assert adaptive.mass_balance.integration == "trapezoid"
    assert abs(adaptive.mass_balance.closure_error) < 1e-3 and adaptive.mass_balance.closes
