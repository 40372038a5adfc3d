"""Thermal solve start and stop, without OpenFOAM: the buoyant case starts at the well-mixed
equilibrium T_mix = T_supply + Q / (rho cp V_supply) (initial T and Boussinesq T_ref), and a run
whose energy balance is off by more than 2 % is never recorded converged or time-averaged."""

from __future__ import annotations

import re

import pytest

from roomflow.core.contracts.case import CaseInfo
from roomflow.core.foam import FoamLog, PhysicsParams
from roomflow.core.foam_thermal import CP, RHO
from roomflow.solve import thermal
from roomflow.solve.convergence import ConvergenceCriteria, ConvergenceMonitor
from roomflow.solve.solve_case import patch_groups
from roomflow.solve.thermal import ThermalParams, mixed_temperature_c, prepare_thermal, supply_flow_m3s

VENT = {"kind": "supply", "group": "inlet", "size": (0.3, 0.3), "area_m2": 0.09, "mesh_faces": 9,
        "velocity": (0.0, 0.0, -0.5), "k": 0.015, "epsilon": 0.004, "concentration": 0.0}


def _case(supply_flows) -> CaseInfo:
    """Two seated and one standing occupant, supplies with the given design flows (None: velocity only)."""
    patches = [dict(VENT, id=f"s{i}", centre=(0.5 + i, 0.8), design_flow_m3s=f) for i, f in enumerate(supply_flows)]
    patches.append(dict(VENT, id="e1", kind="exhaust", group="outlet", centre=(3.5, 0.3), design_flow_m3s=None))
    people = [{"id": f"p{i}", "posture": posture, "lower": (1.0 + i, 1.0, 0.0), "upper": (1.5 + i, 1.5, 1.3)}
              for i, posture in enumerate(("seated", "seated", "standing"))]
    return CaseInfo.model_validate({"configuration": "occupants", "room_size": (5.0, 4.0, 3.0), "volume_m3": 60.0,
                                    "cells": 1000, "base_cell_m": 0.2, "patches": patches, "monitors": {},
                                    "wall_patches": ["walls"], "occupants": people, "snapped": False})


def test_mixed_temperature_from_the_sources_and_the_imposed_flow():
    # the classroom: 25 people, 1765 W into 720 L/s of 18 C air -> 20.03 C at the exhaust
    assert mixed_temperature_c(18.0, 1765.0, 0.72) == pytest.approx(20.03, abs=0.005)
    info = _case([0.045, None])  # the second supply is velocity-driven: 0.5 m/s x 0.09 m^2
    assert supply_flow_m3s(patch_groups(info), info) == pytest.approx(0.09)
    with pytest.raises(Exception, match="nowhere to go"):
        mixed_temperature_c(18.0, 70.0, 0.0)


def _prepare(tmp_path, monkeypatch, params: ThermalParams):
    def fake_topo_set(app, case, args, log_path, **_):  # every heat zone holds cells
        names = re.findall(r"name\s+(heat_\w+);", (case / "system/topoSetDict").read_text())
        log_path.write_text("".join(f"cellZoneSet {n} now size 4\n" for n in names))

    monkeypatch.setattr(thermal, "run_foam_app", fake_topo_set)
    info = _case([0.045, 0.045])
    setup = prepare_thermal(tmp_path, info, patch_groups(info), PhysicsParams(), params, {}, tmp_path, 1)
    return setup, (tmp_path / "0/T").read_text(), (tmp_path / "constant/transportProperties").read_text()


def test_the_buoyant_case_starts_at_the_mixed_temperature(tmp_path, monkeypatch):
    setup, field, transport = _prepare(tmp_path, monkeypatch, ThermalParams(enabled=True))
    expected = 18.0 + (70 + 70 + 75) / (RHO * CP * 0.09)  # 215 W into 90 L/s: 19.98 C
    assert setup.heat_w == pytest.approx(215.0) and setup.supply_flow_m3s == pytest.approx(0.09)
    assert setup.mixed_temperature_c == pytest.approx(expected)
    assert setup.initial_temperature_c == setup.reference_temperature_c == pytest.approx(expected)
    kelvin = float(re.search(r"internalField\s+uniform\s+([\d.eE+-]+);", field).group(1))
    assert kelvin == pytest.approx(expected + 273.15)
    assert float(re.search(r"TRef\s+\[[^]]*\]\s+([\d.eE+-]+);", transport).group(1)) == pytest.approx(expected + 273.15)
    assert setup.temperatures()["mixed_temperature_c"] == pytest.approx(expected)
    alphat = (tmp_path / "0/alphat").read_text()  # no turbulent heat diffusion across the supply faces
    for supply in ("s0", "s1"):
        entry = re.search(rf"\n\s+{supply}\s*\{{([^}}]*)\}}", alphat).group(1)
        assert "fixedValue" in entry and "uniform 0" in entry
    assert "alphatJayatillekeWallFunction" in alphat  # walls keep their wall function


def test_a_given_room_temperature_still_sets_the_start(tmp_path, monkeypatch):
    setup, field, _ = _prepare(tmp_path, monkeypatch, ThermalParams(enabled=True, room_temperature_c=22.0))
    assert setup.initial_temperature_c == 22.0 and setup.mixed_temperature_c == pytest.approx(19.98, abs=0.01)
    assert "uniform 295.15" in field


SETTLED = {"T": 5e-5, "p_rgh": 5e-4, "k": 1e-5, "epsilon": 1e-5}


def _run(balance_error, cap=30, window=0):
    """A run whose residuals have settled from the start (no monitors); the energy balance is
    ``balance_error(averaged_after)``. Returns (iteration it asked to stop at or None, record)."""
    criteria = ConvergenceCriteria(average_window=window, monitor_window=10)
    asked = []
    monitor = ConvergenceMonitor(criteria, None, [], cap, balance=lambda after: asked.append(after) or balance_error(after))
    log = FoamLog()
    for index in range(1, cap + 1):
        log.residuals.append(dict(SETTLED))
        if monitor(log) is not None:
            return index, monitor.record(log), asked
    return None, monitor.record(log), asked


def test_an_open_energy_balance_blocks_the_stop_and_the_converged_record():
    stopped, record, _ = _run(lambda after: 0.05)
    assert stopped is None and not record.converged and record.verdict == "not converged"
    assert "energy balance: enthalpy out differs from heat in by +5.0%" in record.reason
    stopped, record, asked = _run(lambda after: -0.01)
    assert stopped == 1 and record.converged and "energy balance -1%" in record.reason
    assert asked == [None, None]  # at the stop and again on the last iteration written


def test_a_time_averaged_thermal_run_needs_the_window_balance():
    # residuals never settle (T high): the run reaches the cap and is averaged over the last 10
    def run(window_error):
        criteria = ConvergenceCriteria(average_window=10, monitor_window=5)
        monitor = ConvergenceMonitor(criteria, None, [], 30, balance=lambda after: 0.3 if after is None else window_error)
        log = FoamLog()
        for _ in range(30):
            log.residuals.append(dict(SETTLED, T=1e-2))
            assert monitor(log) is None
        return monitor.record(log)

    closed = run(0.01)
    assert closed.verdict == "time-averaged" and "energy balance +1% over the averaged iterations" in closed.reason
    closed_late = run(0.04)
    assert closed_late.verdict == "not converged" and "+4.0% over the averaged iterations" in closed_late.reason


def test_the_balance_is_blind_to_the_iterate_s_continuity_error(tmp_path):
    """Exhaust carries 5e-4 more air than the supply (a SIMPLE iterate's continuity error) at the
    well-mixed temperature: the heat carried above the supply air is the 70 W put in; a kelvin
    sum phi T would count 1.2 x 1006 x 2.25e-5 m^3/s x 292 K = 7.9 W more (+11 %)."""
    from types import SimpleNamespace

    from roomflow.solve.thermal import energy_balance

    def table(name, value):
        folder = tmp_path / "postProcessing" / name / "0"
        folder.mkdir(parents=True)
        (folder / "surfaceFieldValue.dat").write_text(f"# Time\tsum(phi)\n1\t{value!r}\n")

    supply, exhaust = 0.045, 0.045 * (1 + 5e-4)
    supply_k, mixed_k = 291.15, 291.15 + 70.0 / (RHO * CP * 0.045)
    table("flow_s1", -supply), table("heat_s1", -supply * supply_k)
    table("flow_e1", exhaust), table("heat_e1", exhaust * mixed_k)
    info = SimpleNamespace(patches=[SimpleNamespace(id="s1", group="inlet"), SimpleNamespace(id="e1", group="outlet")])
    energy = energy_balance(tmp_path, info, [SimpleNamespace(watts=70.0)], ThermalParams())
    assert energy["closure_error"] == pytest.approx(0.0, abs=1e-3)
    assert energy["net_vent_flow_fraction"] == pytest.approx(5e-4)
    assert energy["exhaust_temperature_c"] == pytest.approx(mixed_k - 273.15)
