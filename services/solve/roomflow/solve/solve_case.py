"""Solve a meshed case: steady RANS (simpleFoam), then the frozen-flow passive scalar, then the
``results`` folder (METHOD.md steps 15-16).

Results layout (the metrics stage reads it; see :func:`solve_case`): ``case_info.json``,
``probes.csv``, ``volume_average.csv``, ``outlet_flux.csv``, ``slice_horizontal.csv``,
``slice_vertical.csv``, ``residuals.csv``, ``fields/`` and ``setup/`` (the dictionaries the solve
ran, for ``roomflow export``): only what the inputs determine, so two
runs of one solve step give one results hash (and metrics one cache key). The OpenFOAM logs go to
a separate ``logs`` folder and the wall/CPU times to ``timings.json`` (:class:`SolveTimings`).
"""

from __future__ import annotations

import csv
import gzip
import json
import logging
import math
import re
import shutil
import time
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, Field

from roomflow.core.errors import InputError
from roomflow.core.contracts.case import CaseInfo, load_case_info
from roomflow.core.params import StageParams
from roomflow.core.progress import Progress
from roomflow.solve.convergence import ConvergenceCriteria, ConvergenceMonitor
from roomflow.solve.thermal import APPLICATION as THERMAL_APPLICATION
from roomflow.solve.thermal import ThermalParams, energy_balance, prepare_thermal
from roomflow.solve.fields import function_object_header, function_object_table, read_internal_field, use_mean_fields
from roomflow.core.foam import (FoamLog, InletPatch, PatchGroups, PhysicsParams, SteadyNumerics, TurbulenceModel,
                                 field_average_function, patch_flux_function, probes_function, run_foam_app,
                                 turbulence_fields, volume_average_function, write_age_case, write_scalar_case,
                                 write_steady_case)

log = logging.getLogger("roomflow.solve.solve_case")


class SolveParams(StageParams):
    """Parameters of the solve stage (defaults: METHOD.md steps 15-16)."""

    iterations: int = Field(default=1000, ge=1, description="SIMPLE iteration cap (the solve stops earlier once "
                                                            "converged; see convergence)")
    convergence: ConvergenceCriteria = Field(default_factory=ConvergenceCriteria,
                                             description="residual and monitor-speed stop test, time-averaged fallback")
    relaxation: float = Field(default=0.9, gt=0, le=1, description=(
        "SIMPLEC equation relaxation of U, k, epsilon/omega (METHOD.md: 0.7; 0.9 is OpenFOAM's SIMPLEC setting and "
        "reaches the same converged field in about a third of the iterations)"))
    numerics: SteadyNumerics = Field(default_factory=SteadyNumerics,
                                     description="p solver, grad(U) limiter, non-orthogonal correction of the steady solve "
                                                 "(defaults: METHOD.md's)")
    thermal: ThermalParams = Field(default_factory=ThermalParams,
                                   description="buoyant solve with occupant heat and a supply temperature")
    supply_bc: Literal["flow", "velocity"] = Field(
        default="flow", description="flow: flowRateInletVelocity with the design flow (whatever area the mesh cut); "
                                    "velocity: METHOD.md's fixedValue velocity (the flow then follows the meshed area)")
    turbulence_model: TurbulenceModel = Field(default="kEpsilon", description="kEpsilon | realizableKE | kOmegaSST")
    scalar_end_time_s: float | None = Field(default=None, gt=0,
                                            description="scalar window T, s (default: end_time_constants x V/Q)")
    scalar_dt_s: float | None = Field(default=None, gt=0, description="scalar time step, s (default: V/Q / steps_per_time_constant)")
    end_time_constants: float = Field(default=4.0, gt=0, description="default window in nominal time constants V/Q")
    steps_per_time_constant: int = Field(default=200, ge=10, description="default first scalar steps per V/Q")
    scalar_max_dt_time_constants: float | None = Field(
        default=0.05, gt=0, description="adaptive scalar step: second-order implicit (backward, BDF2) from the first step, "
                                        "growing x1.2 per step up to this x V/Q; None, or a given scalar_dt_s: METHOD's "
                                        "fixed-step implicit Euler")
    schmidt_turbulent: float = Field(default=0.7, gt=0, description="turbulent Schmidt number Sc_t")
    nu: float = Field(default=1.5e-5, gt=0, description="kinematic viscosity = molecular diffusivity D, m^2/s")
    inlet_turbulent_diffusion: bool = Field(
        default=False, description="keep nu_t on the supply faces in the scalar run and alphat there in the buoyant "
                                   "solve (False: only molecular diffusion across them; see "
                                   "roomflow.core.foam.write_scalar_case and roomflow.solve.thermal)")
    ranks: int = Field(default=1, ge=1, le=1024, description="MPI ranks (1 = serial)")
    slice_height_m: float = Field(default=1.1, description="z of the horizontal velocity slice, m")
    age_field: bool = Field(default=True, description="solve the steady local mean age of air (a scalar with a unit "
                                                      "volumetric source) on the frozen flow")


class SolveTimings(BaseModel):
    """How long a solve took (not part of ``results``: it differs between runs of one step)."""

    ranks: int = Field(description="MPI ranks")
    wall_seconds: dict[str, float] = Field(description="phase (case_write, simple, scalar, age, log_parse, "
                                                       "results) -> wall seconds")
    seconds_per_simple_iteration: float | None = Field(description="steady solver wall seconds per SIMPLE iteration")
    seconds_per_scalar_step: float | None = Field(description="scalar solver wall seconds per time step")
    cpu_seconds_per_simple_iteration: float | None = Field(description="solver CPU seconds per SIMPLE iteration")
    cpu_seconds_per_scalar_step: float | None = Field(description="solver CPU seconds per scalar time step")


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def load_timings(path: Path) -> SolveTimings:
    """The :class:`SolveTimings` a solve wrote to ``path``."""
    return SolveTimings.model_validate_json(Path(path).read_text())


def copy_writable(source: Path, destination: Path, skip: tuple[str, ...] = ()) -> None:
    """Copy a folder tree with fresh, writable permissions (stage inputs are read-only), leaving out
    anything under a folder named in ``skip``."""
    for path in sorted(Path(source).rglob("*")):
        if set(path.relative_to(source).parts) & set(skip):
            continue
        target = destination / path.relative_to(source)
        if path.is_dir():
            target.mkdir(parents=True, exist_ok=True)
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, target)
    destination.mkdir(parents=True, exist_ok=True)


def patch_groups(info: CaseInfo, supply_bc: str = "flow") -> PatchGroups:
    """Boundary-condition groups from a meshed case's patches (supplies by design flow unless
    ``supply_bc == "velocity"`` or the case carries no flow)."""
    def flow(p) -> float | None:
        if supply_bc == "velocity":
            return None
        return p.design_flow_m3s if p.design_flow_m3s is not None else abs(p.velocity[2]) * p.area_m2

    return PatchGroups(
        inlets=[InletPatch(name=p.id, velocity=p.velocity, k=p.k, epsilon=p.epsilon, concentration=p.concentration,
                           flow_m3s=flow(p))
                for p in info.patches if p.group == "inlet"],
        outlets=[p.id for p in info.patches if p.group == "outlet"])


def _run(app: str, case_dir: Path, logs: Path, ranks: int, progress: Progress | None = None,
         end_time: float | None = None, span: tuple[float, float] = (0.0, 1.0), args: tuple[str, ...] = (),
         tag: str = "", stop_when=None) -> FoamLog:
    """Run ``app`` serial, or decomposed on ``ranks`` ranks (decomposePar before, not after)."""
    name = f"log.{app}{tag}"
    if ranks > 1 and app not in ("decomposePar", "reconstructPar", "postProcess"):
        run_foam_app("decomposePar", case_dir, ["-force"], log_path=logs / f"log.decomposePar{tag}")
        return run_foam_app(app, case_dir, args, log_path=logs / name, progress=progress, ranks=ranks,
                            end_time=end_time, progress_span=span, stop_when=stop_when)
    return run_foam_app(app, case_dir, args, log_path=logs / name, progress=progress, end_time=end_time,
                        progress_span=span, stop_when=stop_when)


def _last_flow(case_dir: Path, patch: str) -> float:
    """Volumetric flow through ``patch`` at the last iteration (sum of phi, m^3/s, + outward)."""
    return float(function_object_table(case_dir, f"flow_{patch}", "surfaceFieldValue.dat")[-1, 1])


def _meshed_area(case_dir: Path, patch: str) -> float | None:
    """Area of the faces the mesh cut into ``patch`` (surfaceFieldValue's header), m^2."""
    value = function_object_header(case_dir, f"flow_{patch}", "surfaceFieldValue.dat", "Area")
    return float(value) if value is not None else None


def vent_records(case_dir: Path, info: CaseInfo) -> list[dict]:
    """Per vent: design and imposed flow (m^3/s), nominal and meshed area (m^2), faces."""
    return [{"id": p.id, "kind": p.kind, "design_flow_m3s": p.design_flow_m3s,
             "imposed_flow_m3s": abs(_last_flow(case_dir, p.id)), "nominal_area_m2": p.area_m2,
             "meshed_area_m2": _meshed_area(case_dir, p.id), "mesh_faces": p.mesh_faces} for p in info.patches]


def _age_field(age_dir: Path, scalar: Path, groups: PatchGroups, monitors, params: SolveParams, logs: Path,
               progress: Progress | None) -> tuple[dict, FoamLog]:
    """The steady local mean age of air (s) on the frozen flow: at the monitors, its volume
    average, and per cell (``cells``, in the mesh's cell order) for the slices."""
    functions = {"volume_average_age": volume_average_function("age")}
    if monitors:
        functions["probes_age"] = probes_function([pos for _, pos in monitors], ("age",))
    write_age_case(age_dir, scalar, groups, params.turbulence_model, functions, params.schmidt_turbulent,
                   ranks=params.ranks)
    age_log = _run("pimpleFoam", age_dir, logs, params.ranks, None, tag=".age")
    if progress is not None:
        progress.report(0.97, "steady age of air solved")
    if params.ranks > 1:
        run_foam_app("reconstructPar", age_dir, ["-latestTime"], log_path=logs / "log.reconstructPar.age")
    latest = _latest_time(age_dir)
    probes = function_object_table(age_dir, "probes_age", "age")[-1, 1:] if monitors else []
    average = function_object_table(age_dir, "volume_average_age", "volFieldValue.dat")[-1, 1]
    cells = read_internal_field(age_dir / latest / "age", 1)
    return {"monitors_s": {name: float(v) for (name, _), v in zip(monitors, probes)},
            "volume_average_s": float(average), "cells": cells}, age_log


def _slices(case_dir: Path, time_name: str, info: CaseInfo, height: float, logs: Path,
            age: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Cell centres within half a (local) cell of z = height and of x = Lx/2, with U (and the age
    of air, s, when given per cell): rows x y z Ux Uy Uz [age_s]."""
    run_foam_app("postProcess", case_dir, ["-func", "writeCellCentres", "-time", time_name],
                 log_path=logs / "log.writeCellCentres")
    run_foam_app("postProcess", case_dir, ["-func", "writeCellVolumes", "-time", time_name],
                 log_path=logs / "log.writeCellVolumes")
    folder = case_dir / time_name
    centres = read_internal_field(folder / "C")
    volumes = read_internal_field(folder / "V", len(centres))
    velocity = read_internal_field(folder / "U", len(centres))
    half = 0.5 * np.cbrt(volumes)
    rows = np.hstack([centres, velocity] + ([age.reshape(-1, 1)] if age is not None and len(age) == len(centres) else []))
    horizontal = rows[np.abs(centres[:, 2] - height) <= half]
    vertical = rows[np.abs(centres[:, 0] - info.room_size[0] / 2) <= half]
    for name in ("C", "Cx", "Cy", "Cz", "V"):
        (folder / name).unlink(missing_ok=True)
    return {"slice_horizontal.csv": horizontal, "slice_vertical.csv": vertical}


FIELDS_SAVED = ("U", "p", "nut", "k", "epsilon", "omega")


def _save_fields(folder: Path, time_dir: Path, age_dir: Path | None = None) -> None:
    """The solved steady fields (and the age of air) gzipped into ``folder`` (OpenFOAM and ParaView
    read ``U.gz`` as ``U``), for ``roomflow export``; ``folder/time`` names the steady time."""
    folder.mkdir(parents=True, exist_ok=True)
    sources = [time_dir / name for name in FIELDS_SAVED if (time_dir / name).exists()]
    if age_dir is not None:
        latest = _latest_time(age_dir)
        sources.append(age_dir / latest / "age")
    for source in sources:
        text = re.sub(r'location\s+"[^"]*";', f'location    "{time_dir.name}";', source.read_text(), count=1)
        (folder / f"{source.name}.gz").write_bytes(gzip.compress(text.encode(), compresslevel=6, mtime=0))
    (folder / "time").write_text(time_dir.name)


SETUP_SKIPPED = ("polyMesh", "triSurface", "extendedFeatureEdgeMesh")  # the mesh case's own, exported from it


def _save_setup(folder: Path, steady: Path) -> None:
    """The steady case's dictionaries as the solve ran them (system/, constant/ without the mesh, 0/),
    for ``roomflow export``: the meshed case's own system/ holds the mesh stage's dictionaries."""
    for part in ("system", "constant", "0"):
        copy_writable(steady / part, folder / part, skip=SETUP_SKIPPED)


def _write_csv(path: Path, header: list[str], rows) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for row in rows:
            writer.writerow([f"{v:.9g}" if isinstance(v, float) else v for v in row])


def _latest_time(case_dir: Path) -> str:
    times = [p.name for p in case_dir.iterdir() if p.is_dir() and _is_number(p.name) and float(p.name) > 0]
    if not times:
        raise InputError(f"{case_dir} has no solved time folder")
    return max(times, key=float)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def solve_case(case_dir: Path, params: SolveParams, work_dir: Path, results_dir: Path,
               progress: Progress | None = None, logs_dir: Path | None = None,
               timings_path: Path | None = None) -> dict:
    """Steady RANS + frozen-flow scalar on a copy of ``case_dir``; writes ``results_dir``, the
    OpenFOAM logs to ``logs_dir`` and :class:`SolveTimings` to ``timings_path`` (defaults:
    ``work_dir/logs``, ``work_dir/timings.json``); returns case_info (the dict written to case_info.json).

    Raises FoamRunError (logs kept in logs_dir) if a solver fails or diverges."""
    info = load_case_info(case_dir)
    groups = patch_groups(info, params.supply_bc)
    if not groups.inlets or not groups.outlets:
        raise InputError(f"case {case_dir} needs inlet and outlet patches", hint="re-mesh with supply and exhaust patches")
    results_dir.mkdir(parents=True, exist_ok=True)
    logs = Path(logs_dir) if logs_dir is not None else work_dir / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    steady = work_dir / "steady"
    if steady.exists():
        shutil.rmtree(steady)
    walls: dict[str, float] = {"case_write": 0.0}
    started = time.perf_counter()
    copy_writable(case_dir / "constant", steady / "constant")
    copy_writable(case_dir / "system", steady / "system")
    physics = PhysicsParams(turbulence_model=params.turbulence_model, nu=params.nu, iterations=params.iterations,
                            relaxation=params.relaxation, numerics=params.numerics)
    flows = {f"flow_{p.id}": patch_flux_function(p.id, None) for p in info.patches}
    monitor_names = list(info.monitors)
    if monitor_names:
        flows["monitor_U"] = probes_function(list(info.monitors.values()), ("U",))
    thermal = params.thermal.enabled or info.thermal  # the run's --thermal, or the scene's flag on this configuration
    averaged_fields = ["U", "p", "phi", "nut", *turbulence_fields(params.turbulence_model)] + \
        (["p_rgh", "T", "alphat"] if thermal else [])
    average_start = params.convergence.average_start(params.iterations)
    if average_start is not None:
        flows["mean_fields"] = field_average_function(averaged_fields, average_start)
    heated = None  # the thermal setup (sources, T_mix) of a buoyant solve
    if thermal:
        heated = prepare_thermal(steady, info, groups, physics, params.thermal, flows, logs, params.ranks,
                                 inlet_turbulent_diffusion=params.inlet_turbulent_diffusion)
    else:
        write_steady_case(steady, groups, physics, flows, ranks=params.ranks)
    walls["case_write"] += time.perf_counter() - started

    def balance(averaged_after: int | None) -> float | None:
        return energy_balance(steady, info, heated.sources, params.thermal, averaged_after)["closure_error"]

    monitor = ConvergenceMonitor(params.convergence, steady / "postProcessing/monitor_U/0/U" if monitor_names else None,
                                 monitor_names, params.iterations,
                                 balance=balance if heated is not None and heated.sources else None)
    application = THERMAL_APPLICATION if heated is not None else "simpleFoam"
    simple_log = _run(application, steady, logs, params.ranks, progress, params.iterations, (0.0, 0.6),
                      stop_when=monitor)
    convergence = monitor.record(simple_log)
    if convergence.verdict != "converged":
        log.warning("%s: SIMPLE %s: %s", info.configuration, convergence.verdict, convergence.reason)
    if params.ranks > 1:
        run_foam_app("reconstructPar", steady, ["-latestTime"], log_path=logs / "log.reconstructPar")
    steady_time = _latest_time(steady)
    if monitor.uses_average(simple_log):  # the mean fields stand in for the last iterate from here on (energy too)
        use_mean_fields(steady / steady_time, averaged_fields)
    for leftover in (steady / steady_time).glob("*Mean"):
        leftover.unlink()
    averaged = monitor.uses_average(simple_log)
    energy = energy_balance(steady, info, heated.sources, params.thermal, average_start if averaged else None,
                            heated.temperatures()) if heated is not None else None
    supply_flow = sum(abs(_last_flow(steady, p.id)) for p in info.patches if p.group == "inlet")
    outlet_flow = {p.id: _last_flow(steady, p.id) for p in info.patches if p.group == "outlet"}
    tau = info.volume_m3 / supply_flow
    end_time = params.scalar_end_time_s or params.end_time_constants * tau
    dt = params.scalar_dt_s or _nice_step(tau / params.steps_per_time_constant)
    end_time = dt * math.ceil(end_time / dt - 1e-9)
    max_dt = params.scalar_max_dt_time_constants * tau \
        if params.scalar_max_dt_time_constants and params.scalar_dt_s is None else None  # a given step stays fixed
    adaptive = max_dt is not None and max_dt > dt

    started = time.perf_counter()
    scalar = work_dir / "scalar"
    monitors = list(info.monitors.items())
    functions = {"probes": probes_function([pos for _, pos in monitors]),
                 "volume_average": volume_average_function("C"),
                 **{f"flux_{name}": patch_flux_function(name, "C") for name in outlet_flow}}
    write_scalar_case(scalar, steady, steady_time, groups, params.turbulence_model, end_time, dt, params.nu,
                      functions, ranks=params.ranks, schmidt_turbulent=params.schmidt_turbulent,
                      inlet_turbulent_diffusion=params.inlet_turbulent_diffusion, max_delta_t=max_dt,
                      time_scheme="backward" if adaptive else "Euler")
    walls["case_write"] += time.perf_counter() - started
    scalar_log = _run("pimpleFoam", scalar, logs, params.ranks, progress, end_time, (0.6, 0.95), tag=".scalar")
    age, age_log = _age_field(work_dir / "age", scalar, groups, monitors, params, logs, progress) \
        if params.age_field else (None, None)

    started = time.perf_counter()
    _write_results(results_dir, info, monitors, outlet_flow, scalar, simple_log, params.turbulence_model)
    columns = ["x", "y", "z", "Ux", "Uy", "Uz"] + (["age_s"] if age is not None else [])
    for name, rows in _slices(steady, steady_time, info, params.slice_height_m, logs,
                              age["cells"] if age is not None else None).items():
        _write_csv(results_dir / name, columns, rows.tolist())
    _save_fields(results_dir / "fields", steady / steady_time, age_dir=(work_dir / "age") if age is not None else None)
    _save_setup(results_dir / "setup", steady)
    results_seconds = time.perf_counter() - started
    walls.update(simple=simple_log.wall_seconds, scalar=scalar_log.wall_seconds,
                 age=age_log.wall_seconds if age_log is not None else 0.0,
                 log_parse=simple_log.parse_seconds + scalar_log.parse_seconds, results=results_seconds)
    case_info = {
        "configuration": info.configuration, "volume_m3": info.volume_m3, "supply_flow_m3s": supply_flow,
        "cells": info.cells, "monitors": {k: list(v) for k, v in monitors},
        "turbulence_model": params.turbulence_model, "simple_iterations": convergence.iterations,
        "simple_iteration_cap": params.iterations, "convergence": convergence.model_dump(),
        "supply_bc": params.supply_bc, "vents": vent_records(steady, info),
        "age_field": {k: v for k, v in age.items() if k != "cells"} if age is not None else None,
        "physics": "thermal" if heated is not None else "isothermal", "energy_balance": energy,
        "steady_application": application,
        "final_residuals": simple_log.final_residuals, "scalar_dt_s": None if adaptive else dt, "scalar_end_time_s": end_time,
        "scalar_first_dt_s": dt, "scalar_max_dt_s": max_dt if adaptive else dt,
        "scalar_steps": "adaptive" if adaptive else "fixed", "scalar_time_scheme": "backward" if adaptive else "Euler", "scalar_step_count": len(scalar_log.times),
        "ranks": params.ranks,
        "exhaust_patches": list(outlet_flow), "supply_patches": [p.id for p in info.patches if p.group == "inlet"],
        "exhaust_flow_m3s": outlet_flow, "nominal_time_constant_s": tau,
    }
    (results_dir / "case_info.json").write_text(json.dumps(case_info, indent=1))
    timings = SolveTimings(ranks=params.ranks, wall_seconds={k: round(v, 4) for k, v in walls.items()},
                           seconds_per_simple_iteration=_finite(simple_log.seconds_per_step),
                           seconds_per_scalar_step=_finite(scalar_log.seconds_per_step),
                           cpu_seconds_per_simple_iteration=_finite(simple_log.cpu_seconds_per_step),
                           cpu_seconds_per_scalar_step=_finite(scalar_log.cpu_seconds_per_step))
    timings_path = Path(timings_path) if timings_path is not None else work_dir / "timings.json"
    timings_path.parent.mkdir(parents=True, exist_ok=True)
    timings_path.write_text(timings.model_dump_json(indent=1))
    if progress is not None:
        progress.report(1.0, f"t50 inputs written ({len(monitors)} monitors)")
    return case_info


def _nice_step(step: float) -> float:
    """``step`` rounded down to 1, 2 or 5 x 10^n seconds."""
    exponent = math.floor(math.log10(step))
    for mantissa in (5, 2, 1):
        if mantissa * 10**exponent <= step:
            return float(mantissa * 10**exponent)
    return float(10**exponent)


def _write_results(results_dir: Path, info: CaseInfo, monitors, outlet_flow: dict[str, float], scalar: Path,
                   simple_log: FoamLog, model: str) -> None:
    """probes.csv, volume_average.csv, outlet_flux.csv (each with the t = 0 row: C = 1) and residuals.csv."""
    probes = function_object_table(scalar, "probes", "C")
    if np.isnan(probes[:, 1:]).any() or (probes[:, 1:] < -1e29).any():
        raise InputError("a monitor point fell outside the mesh (probe returned no value)",
                         hint="move the monitor away from walls and objects")
    first = np.array([[0.0] + [1.0] * len(monitors)])
    _write_csv(results_dir / "probes.csv", ["time_s", *[m for m, _ in monitors]],
               np.vstack([first, probes[:, : len(monitors) + 1]]).tolist())
    average = function_object_table(scalar, "volume_average", "volFieldValue.dat")
    _write_csv(results_dir / "volume_average.csv", ["time_s", "C_mean"], np.vstack([[0.0, 1.0], average[:, :2]]).tolist())
    columns = [function_object_table(scalar, f"flux_{name}", "surfaceFieldValue.dat") for name in outlet_flow]
    times = columns[0][:, 0]
    flux = np.column_stack([c[: len(times), 1] for c in columns])
    flux = np.vstack([[outlet_flow[name] for name in outlet_flow], flux])  # t = 0: C = 1 at every outlet
    table = np.column_stack([np.concatenate([[0.0], times]), flux, flux.sum(axis=1)])
    _write_csv(results_dir / "outlet_flux.csv", ["time_s", *outlet_flow, "total"], table.tolist())
    names = ["Ux", "Uy", "Uz", "p", *turbulence_fields(model)]
    _write_csv(results_dir / "residuals.csv", ["iteration", *names],
               [[index + 1, *[row.get(n, float("nan")) for n in names]] for index, row in enumerate(simple_log.residuals)])
