"""Per-vent flow check (1 %) and meshed-area warning (20 %) in metrics.json."""

from __future__ import annotations

import pytest

from roomflow.metrics.compute import vent_flows


def _supply(imposed, meshed=0.09, design=0.045):
    return {"id": "supply_1", "kind": "supply", "design_flow_m3s": design, "imposed_flow_m3s": imposed,
            "nominal_area_m2": 0.09, "meshed_area_m2": meshed}


def _exhaust(imposed, meshed=0.09):
    return {"id": "exhaust_1", "kind": "exhaust", "design_flow_m3s": None, "imposed_flow_m3s": imposed,
            "nominal_area_m2": 0.09, "meshed_area_m2": meshed}


def test_imposed_design_flow_passes_and_a_small_cut_area_is_warned():
    vents, ok, warnings = vent_flows([_supply(0.045, meshed=0.0616), _exhaust(0.04499, meshed=0.0616)], 0.045)
    assert ok is True
    supply = vents[0]
    assert supply.flow_error == pytest.approx(0.0) and supply.area_difference == pytest.approx(0.0616 / 0.09 - 1)
    assert len(warnings) == 2 and all("meshed area" in w and "-32%" in w for w in warnings)


def test_a_fixed_velocity_flow_that_follows_the_mesh_fails_the_check():
    # 0.5 m/s over the 0.0616 m2 the coarse mesh cut: 30.8 of 45 L/s
    vents, ok, warnings = vent_flows([_supply(0.0308, meshed=0.0616), _exhaust(0.0308, meshed=0.0616)], 0.0308)
    assert ok is False and vents[0].flow_ok is False
    assert any(w.startswith("FLOW CHECK FAILS: supply supply_1 carries 30.8 L/s, design 45 L/s") for w in warnings)


def test_unbalanced_exhausts_fail_the_check():
    _, ok, warnings = vent_flows([_supply(0.045), _exhaust(0.040)], 0.045)
    assert ok is False and any("exhausts carry 40 L/s" in w for w in warnings)
