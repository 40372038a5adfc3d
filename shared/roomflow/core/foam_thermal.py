"""The buoyant (thermal) steady case: buoyantBoussinesqSimpleFoam (OpenFOAM v1912), occupants as
heat sources, supply air temperature, adiabatic walls.

Boussinesq: rho_k = 1 - beta (T - T_ref) in the momentum equation, kinematic pressure p_rgh;
beta = 1/T_ref of an ideal gas (3.39e-3 1/K at 22 C), Pr = 0.71, Pr_t = 0.85. Boundaries: walls
noSlip, p_rgh fixedFluxPressure, T zeroGradient (adiabatic), alphat Jayatilleke wall function;
supplies U as in :func:`roomflow.core.foam.boundary_fields` (flowRateInletVelocity), T fixed at the
supply temperature; exhausts p_rgh = 0, T inletOutlet. Each heat source is a
``scalarSemiImplicitSource`` on T over a cellZone (the air cells of a box around the body):
Q / (rho cp) K m^3/s, rho = 1.2 kg/m^3, cp = 1006 J/(kg K) (the energy equation is in T). SIMPLE
(not consistent) with the relaxation of OpenFOAM's hotRoom tutorial for this solver (p_rgh 0.7;
U 0.3, T 0.5, k/epsilon 0.7).
"""

from __future__ import annotations

import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pydantic import BaseModel, Field

from roomflow.core.foam import (PatchGroups, PhysicsParams, _uniform, boundary_fields, control_dict,
                                decompose_par_dict, steady_fv_schemes, turbulence_fields, turbulence_properties,
                                write_fields, write_foam_file)

RHO = 1.2  # kg/m^3, air at ~20 C
CP = 1006.0  # J/(kg K)
KELVIN = 273.15


class HeatSource(BaseModel):
    """A sensible heat source over the air cells of a box (room frame, metres)."""

    name: str = Field(description="cellZone name")
    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    watts: float = Field(gt=0, description="sensible heat, W")


class ThermalSetup(BaseModel):
    supply_temperature_c: float = 18.0
    room_temperature_c: float = Field(default=22.0, description="initial and reference temperature T_ref, C")
    prandtl: float = 0.71
    prandtl_turbulent: float = 0.85
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)

    @property
    def beta(self) -> float:
        """Thermal expansion of an ideal gas at T_ref, 1/K."""
        return 1.0 / (self.room_temperature_c + KELVIN)


_DIMENSIONS = {"T": "[0 0 0 1 0 0 0]", "p_rgh": "[0 2 -2 0 0 0 0]", "alphat": "[0 2 -1 0 0 0 0]"}


def heat_zone_topo_set(sources: Sequence[HeatSource]) -> dict[str, Any]:
    """topoSetDict: one cellZone per source from the cells whose centres lie in its box."""
    actions = []
    for s in sources:
        box = f"({s.lower[0]!r} {s.lower[1]!r} {s.lower[2]!r}) ({s.upper[0]!r} {s.upper[1]!r} {s.upper[2]!r})"
        actions.append({"name": f"{s.name}_cells", "type": "cellSet", "action": "new", "source": "boxToCell", "box": box})
        actions.append({"name": s.name, "type": "cellZoneSet", "action": "new", "source": "setToCellZone",
                        "set": f"{s.name}_cells"})
    return {"actions": actions}


def heat_fv_options(sources: Sequence[HeatSource]) -> dict[str, Any]:
    """fvOptions: Q / (rho cp) K m^3/s into T over each source's cellZone."""
    return {f"heat_{s.name}": {"type": "scalarSemiImplicitSource", "selectionMode": "cellZone", "cellZone": s.name,
                               "volumeMode": "absolute", "injectionRateSuSp": {"T": (s.watts / (RHO * CP), 0)}}
            for s in sources}


def buoyant_fields(groups: PatchGroups, physics: PhysicsParams, thermal: ThermalSetup
                   ) -> dict[str, tuple[str, str, dict[str, Any]]]:
    """0/ fields for buoyantBoussinesqSimpleFoam (U, p, p_rgh, T, alphat, nut, k, epsilon)."""
    fields = boundary_fields(groups, physics.turbulence_model, physics.initial_k, physics.initial_epsilon)
    room, supply = thermal.room_temperature_c + KELVIN, thermal.supply_temperature_c + KELVIN
    inlets, outlets = [i.name for i in groups.inlets], list(groups.outlets)
    p_rgh: dict[str, Any] = {'".*"': {"type": "fixedFluxPressure", "value": "uniform 0"}}
    p_rgh.update({name: {"type": "fixedValue", "value": "uniform 0"} for name in outlets})
    temperature: dict[str, Any] = {'".*"': {"type": "zeroGradient"}}
    temperature.update({name: {"type": "fixedValue", "value": _uniform(supply)} for name in inlets})
    temperature.update({name: {"type": "inletOutlet", "inletValue": _uniform(room), "value": _uniform(room)}
                        for name in outlets})
    alphat: dict[str, Any] = {'".*"': {"type": "alphatJayatillekeWallFunction", "Prt": thermal.prandtl_turbulent,
                                       "value": "uniform 0"}}
    alphat.update({name: {"type": "calculated", "value": "uniform 0"} for name in inlets + outlets})
    pressure = {'".*"': {"type": "calculated", "value": "uniform 0"}}
    for boundary in (p_rgh, temperature, alphat, pressure):
        boundary.update({name: {"type": "empty"} for name in groups.empty})
    fields["p"] = ("volScalarField", _uniform(0), pressure)
    fields["p_rgh"] = ("volScalarField", _uniform(0), p_rgh)
    fields["T"] = ("volScalarField", _uniform(room), temperature)
    fields["alphat"] = ("volScalarField", _uniform(0), alphat)
    return fields


def buoyant_fv_solution(model: str) -> dict[str, Any]:
    names = "|".join(["U", "T", *turbulence_fields(model)])
    return {
        "solvers": {'"p_rgh.*"': {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-7, "relTol": 0.01},
                    f'"({names})"': {"solver": "PBiCGStab", "preconditioner": "DILU", "tolerance": 1e-7, "relTol": 0.1}},
        "SIMPLE": {"momentumPredictor": "no", "nNonOrthogonalCorrectors": 0, "pRefCell": 0, "pRefValue": 0,
                   "residualControl": {}},
        "relaxationFactors": {"fields": {"p_rgh": 0.7},
                              "equations": {"U": 0.3, "T": 0.5, **{n: 0.7 for n in turbulence_fields(model)}}},
    }


def write_buoyant_case(case_dir: Path, groups: PatchGroups, physics: PhysicsParams, thermal: ThermalSetup,
                       functions: Mapping[str, Any] | None = None, ranks: int = 1) -> None:
    """system/, constant/ (not the mesh) and 0/ for buoyantBoussinesqSimpleFoam; the heat-source
    cellZones must exist (topoSet with :func:`heat_zone_topo_set`) and system/fvOptions is written
    by the caller (:func:`heat_fv_options`)."""
    case_dir = Path(case_dir)
    model = physics.turbulence_model
    write_foam_file(case_dir / "system/controlDict",
                    control_dict("buoyantBoussinesqSimpleFoam", physics.iterations, 1, physics.iterations, functions))
    schemes = steady_fv_schemes(model)
    schemes["divSchemes"]["div(phi,T)"] = "bounded Gauss upwind"
    write_foam_file(case_dir / "system/fvSchemes", schemes)
    write_foam_file(case_dir / "system/fvSolution", buoyant_fv_solution(model))
    write_foam_file(case_dir / "constant/turbulenceProperties", turbulence_properties(model))
    write_foam_file(case_dir / "constant/transportProperties", {
        "transportModel": "Newtonian", "nu": f"[0 2 -1 0 0 0 0] {physics.nu!r}",
        "beta": f"[0 0 0 -1 0 0 0] {thermal.beta!r}", "TRef": f"[0 0 0 1 0 0 0] {thermal.room_temperature_c + KELVIN!r}",
        "Pr": f"[0 0 0 0 0 0 0] {thermal.prandtl!r}", "Prt": f"[0 0 0 0 0 0 0] {thermal.prandtl_turbulent!r}"})
    write_foam_file(case_dir / "constant/g", {"dimensions": "[0 1 -2 0 0 0 0]",
                                              "value": "(" + " ".join(repr(float(c)) for c in thermal.gravity) + ")"},
                    foam_class="uniformDimensionedVectorField", location="constant")
    if ranks > 1:
        write_foam_file(case_dir / "system/decomposeParDict", decompose_par_dict(ranks))
    zero = case_dir / "0"
    if zero.exists():
        shutil.rmtree(zero)
    fields = buoyant_fields(groups, physics, thermal)
    plain = {k: v for k, v in fields.items() if k not in _DIMENSIONS}
    write_fields(zero, plain)
    for name in _DIMENSIONS:
        foam_class, internal, boundary = fields[name]
        write_foam_file(zero / name, {"dimensions": _DIMENSIONS[name], "internalField": internal,
                                      "boundaryField": boundary}, foam_class=foam_class, location="0")
