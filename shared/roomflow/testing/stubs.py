"""Stand-ins for the heavy stages (mesh, solve) behind the same stage interface, for bus tests.

Importing this module registers ``stubsleep`` (sleeps, for throughput benches) and ``mesh`` and
``solve`` under their real names, inputs, outputs
and parameter models (the real ones, so a real submission validates the same way), with
version ``<real>+stub`` so their cache keys never mix with real results:

- mesh writes a case folder holding only ``roomflow_case.json`` (shell size and volume, the
  scene's vents as patches, the configuration);
- solve writes a real-format results folder for a well-mixed room of that volume and supply
  flow (:func:`roomflow.metrics.synthetic_results.write_results_folder`), so the real metrics
  stage reads it; t50 and friends differ per room and configuration.

Each runs for ``ROOMFLOW_STUB_SECONDS`` (default 0.2 s, sleeping: I/O bound like a remote solver)
and, when ``ROOMFLOW_STUB_LOG`` names a file, appends ``start <stage> <sha256 of its params and
inputs> <pid>`` before and ``end ...`` after (a test counts how often each step really ran, and
which runs a SIGKILL cut short: a start with no end).

    python -m roomflow.core.bus.pool mesh,solve --preload roomflow.testing.stubs --nats URL --store URL
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

from roomflow.core.contracts.case import CASE_INFO_NAME, CaseInfo, PatchInfo
from roomflow.core.contracts.scene import Scene
from pydantic import Field

from roomflow.core.params import StageParams
from roomflow.core.stages import StageContext, get_stage, stage

_real_mesh = get_stage("mesh")
_real_solve = get_stage("solve")


def _pause_and_log(ctx: StageContext, name: str, params) -> None:
    digest = hashlib.sha256(params.model_dump_json().encode())
    for input_name, path in sorted(ctx.inputs.items()):
        target = path / CASE_INFO_NAME if path.is_dir() else path
        digest.update(input_name.encode() + target.read_bytes())
    _log(f"start {name} {digest.hexdigest()} {os.getpid()}")
    time.sleep(float(os.environ.get("ROOMFLOW_STUB_SECONDS", "0.2")))
    _log(f"end {name} {digest.hexdigest()} {os.getpid()}")


def _log(line: str) -> None:
    path = os.environ.get("ROOMFLOW_STUB_LOG")
    if path:
        with open(path, "a") as handle:  # one short append per line: atomic on a local file system
            handle.write(line + "\n")


@stage("mesh", version=f"{_real_mesh.version}+stub", params=_real_mesh.params_model, inputs=_real_mesh.inputs,
       outputs=_real_mesh.outputs, optional_inputs=tuple(_real_mesh.optional_inputs))
def stub_mesh(ctx: StageContext, params) -> dict[str, Path]:
    """Stand-in mesh: a case folder with roomflow_case.json only (no OpenFOAM)."""
    scene = Scene.model_validate_json(ctx.inputs["scene"].read_text())
    configuration = params.configuration
    case = ctx.output_path("case")
    case.mkdir(parents=True, exist_ok=True)
    furniture = sum(obj.size[0] * obj.size[1] * obj.size[2] * 0.3 for obj in scene.objects_in(configuration))
    patches = [PatchInfo(id=vent.id, kind=vent.kind, group="inlet" if vent.kind == "supply" else "outlet",
                         centre=vent.centre, size=vent.size, area_m2=vent.area, mesh_faces=4,
                         velocity=(0.0, 0.0, -vent.design_flow_m3s / vent.area) if vent.kind == "supply"
                         else (0.0, 0.0, 0.0), design_flow_m3s=vent.design_flow_m3s if vent.kind == "supply" else None,
                         k=vent.k, epsilon=vent.epsilon, concentration=vent.concentration)
               for vent in scene.supply_patches + scene.exhaust_patches]
    info = CaseInfo(configuration=configuration, room_size=tuple(scene.shell.size),
                    volume_m3=scene.shell.volume - furniture, cells=1000, base_cell_m=0.2, patches=patches,
                    monitors={}, wall_patches=["walls"])
    (case / CASE_INFO_NAME).write_text(info.model_dump_json(indent=1))
    report = ctx.output_path("mesh_report.json")
    report.write_text(json.dumps({"cells": info.cells, "volume_m3": info.volume_m3, "stub": True}))
    _pause_and_log(ctx, "mesh", params)
    return {"case": case, "mesh_report": report}


@stage("solve", version=f"{_real_solve.version}+stub", params=_real_solve.params_model, inputs=_real_solve.inputs,
       outputs=_real_solve.outputs, resources="mpi")
def stub_solve(ctx: StageContext, params) -> dict[str, Path]:
    """Stand-in solve: a well-mixed decay in the real results format (metrics reads it), and the
    real stage's ``logs`` folder and ``timings`` JSON (no step reads them)."""
    from roomflow.metrics.synthetic_results import write_results_folder
    from roomflow.solve.solve_case import SolveTimings

    info = CaseInfo.model_validate(json.loads((ctx.inputs["case"] / CASE_INFO_NAME).read_text()))
    supply = sum(abs(p.velocity[2]) * p.area_m2 for p in info.patches if p.kind == "supply") or 0.05
    tau = info.volume_m3 / supply
    results = ctx.output_path("results")
    write_results_folder(results, configuration=info.configuration, volume_m3=info.volume_m3,
                         supply_flow_m3s=supply, monitor_time_constants_s={"m1": 1.1 * tau},
                         dt_s=max(1.0, tau / 50), end_time_s=3 * tau, flux_from_zero=True)
    _pause_and_log(ctx, "solve", params)
    logs = ctx.output_path("logs")
    logs.mkdir(exist_ok=True)
    (logs / "log.stub").write_text(f"stand-in solve of {info.configuration}\n")
    timings = ctx.output_path("timings.json")
    timings.write_text(SolveTimings(ranks=params.ranks, wall_seconds={"simple": 0.0, "scalar": 0.0},
                                    seconds_per_simple_iteration=None, seconds_per_scalar_step=None,
                                    cpu_seconds_per_simple_iteration=None,
                                    cpu_seconds_per_scalar_step=None).model_dump_json(indent=1))
    return {"results": results, "logs": logs, "timings": timings}


class SleepParams(StageParams):
    seconds: float = Field(default=0.2, ge=0, description="how long the stand-in sleeps, s")
    token: str = Field(default="", description="anything: makes otherwise equal jobs distinct (cache keys)")


@stage("stubsleep", version="1", params=SleepParams, inputs={"after": "any artifact (orders a chain)"},
       outputs={"done": "a small JSON file"}, optional_inputs=("after",))
def stub_sleep(ctx: StageContext, params: SleepParams) -> dict[str, Path]:
    """Sleep (I/O bound, like waiting on a remote solver) and write a marker: for throughput benches."""
    time.sleep(params.seconds)
    out = ctx.output_path("done.json")
    out.write_text(json.dumps({"token": params.token, "seconds": params.seconds}))
    return {"done": out}
