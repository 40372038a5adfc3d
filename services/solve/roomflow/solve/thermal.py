"""The thermal variant of the steady solve: occupants as heat sources, supplied cool air, adiabatic
walls, buoyantBoussinesqSimpleFoam (see :mod:`roomflow.core.foam_thermal`), and its energy balance.

Default sensible heat per occupant from ASHRAE Handbook - Fundamentals (2017), chapter 18,
table 1 (rates of heat gain from occupants of conditioned spaces): seated, very light work
about 70 W sensible; standing, light work about 75 W sensible (the latent part does not heat the
air). Each occupant's heat goes into the air cells of its body's bounding box grown by
``heat_box_margin_m``.
"""

from __future__ import annotations

import re
from pathlib import Path

from pydantic import Field

from roomflow.core.contracts.case import CaseInfo
from roomflow.core.errors import InputError
from roomflow.core.foam import PatchGroups, PhysicsParams, patch_flux_function, run_foam_app, write_foam_file
from roomflow.core.foam_thermal import (CP, RHO, HeatSource, ThermalSetup, heat_fv_options, heat_zone_topo_set,
                                        write_buoyant_case)
from roomflow.core.params import StageParams
from roomflow.solve.fields import function_object_table

APPLICATION = "buoyantBoussinesqSimpleFoam"


class ThermalParams(StageParams):
    """``--thermal``: buoyant steady solve with occupant heat (ASHRAE HoF 2017 ch. 18 table 1)."""

    enabled: bool = Field(default=False, description="solve the buoyant (Boussinesq) flow instead of the isothermal one")
    supply_temperature_c: float = Field(default=18.0, ge=-30, le=60, description="supply air temperature, C")
    room_temperature_c: float = Field(default=22.0, ge=-30, le=60, description="initial room air and T_ref, C")
    seated_heat_w: float = Field(default=70.0, ge=0, description="sensible heat per seated occupant (very light work), W")
    standing_heat_w: float = Field(default=75.0, ge=0, description="sensible heat per standing occupant (light work), W")
    heat_box_margin_m: float = Field(default=0.1, gt=0, description="heat goes into the air within this of the body box, m")


def heat_sources(info: CaseInfo, params: ThermalParams) -> list[HeatSource]:
    """One source per occupant with its posture's sensible heat."""
    margin = params.heat_box_margin_m
    lx, ly, h = info.room_size
    sources = []
    for occupant in info.occupants:
        watts = params.seated_heat_w if occupant.posture == "seated" else params.standing_heat_w
        if watts <= 0:
            continue
        lower = tuple(max(0.0, c - margin) for c in occupant.lower)
        upper = tuple(min(limit, c + margin) for c, limit in zip(occupant.upper, (lx, ly, h)))
        name = "heat_" + re.sub(r"[^A-Za-z0-9_]", "_", occupant.id)
        sources.append(HeatSource(name=name, lower=lower, upper=upper, watts=watts))
    return sources


def prepare_thermal(steady: Path, info: CaseInfo, groups: PatchGroups, physics: PhysicsParams, params: ThermalParams,
                    functions: dict, logs: Path, ranks: int) -> list[HeatSource]:
    """Heat-source cellZones (topoSet), the buoyant case and its fvOptions in ``steady``; adds the
    T-flux function objects of every vent to ``functions``; returns the sources."""
    if info.snapped:
        raise InputError(f"--thermal on configuration {info.configuration!r}: its mesh is snapped to furniture/people; "
                         "buoyantBoussinesqSimpleFoam diverges there even with gravity off and no heat (it rebuilds U "
                         "from face fluxes, fvc::reconstruct, which blows up in snapped cells at table tops against "
                         "walls; simpleFoam with the same SIMPLE settings converges on that mesh)",
                         hint="mesh with snap=false (castellated cells: --param mesh.snap=false / mesh params "
                              "{\"snap\": false}), which the buoyant solve runs on")
    sources = heat_sources(info, params)
    setup = ThermalSetup(supply_temperature_c=params.supply_temperature_c, room_temperature_c=params.room_temperature_c)
    if sources:
        write_foam_file(steady / "system/topoSetDict", heat_zone_topo_set(sources))
        run_foam_app("topoSet", steady, [], log_path=logs / "log.topoSet.heat")
        text = (logs / "log.topoSet.heat").read_text()
        for source in sources:
            sizes = re.findall(rf"cellZoneSet {re.escape(source.name)} now size (\d+)", text)
            if not sizes or int(sizes[-1]) == 0:
                raise InputError(f"occupant heat zone {source.name} holds no air cells",
                                 hint="raise thermal.heat_box_margin_m or refine the mesh around the occupant")
    functions.update({f"heat_{p.id}": patch_flux_function(p.id, "T") for p in info.patches})
    write_buoyant_case(steady, groups, physics, setup, functions, ranks=ranks)
    if sources:
        write_foam_file(steady / "system/fvOptions", heat_fv_options(sources))
    return sources


def energy_balance(steady: Path, info: CaseInfo, sources: list[HeatSource], params: ThermalParams,
                   averaged_after: int | None = None) -> dict:
    """Heat in (W) against the enthalpy the air carries out, rho cp sum over the vents of phi T
    (K m^3/s, outward positive) at the last iteration, or averaged over the iterations after
    ``averaged_after`` (a time-averaged solve); walls are adiabatic, so the two match."""
    def value(name: str) -> float:
        table = function_object_table(steady, name, "surfaceFieldValue.dat")
        rows = table[table[:, 0] > averaged_after] if averaged_after is not None else table[-1:]
        return float((rows if len(rows) else table[-1:])[:, 1].mean())

    carried = sum(value(f"heat_{p.id}") for p in info.patches)
    heat_in = sum(source.watts for source in sources)
    enthalpy_out = RHO * CP * carried
    exhausts = [p for p in info.patches if p.group == "outlet"]
    flow = sum(abs(value(f"flow_{p.id}")) for p in exhausts)
    exhaust_t = sum(value(f"heat_{p.id}") for p in exhausts) / flow - 273.15 if flow else None
    return {"heat_in_w": heat_in, "enthalpy_out_w": enthalpy_out,
            "closure_error": enthalpy_out / heat_in - 1 if heat_in else None,
            "supply_temperature_c": params.supply_temperature_c, "exhaust_temperature_c": exhaust_t,
            "occupants": len(sources), "rho_kg_m3": RHO, "cp_j_kgk": CP,
            "averaged_iterations_after": averaged_after}
