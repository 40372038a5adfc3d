"""The ``solve`` stage: a meshed case -> steady RANS + frozen-flow scalar decay -> ``results``."""

from __future__ import annotations

import shutil
from pathlib import Path

from roomflow.solve.solve_case import SolveParams
from roomflow.core.stages import StageContext, stage


@stage("solve", version="8", params=SolveParams, inputs={"case": "meshed case folder from the mesh stage"},
       outputs={"results": "folder: case_info.json, probes.csv, volume_average.csv, outlet_flux.csv, "
                           "slice_horizontal.csv, slice_vertical.csv (x y z Ux Uy Uz age_s), residuals.csv, "
                           "fields/ (solved U p nut k epsilon age, gzipped), setup/ (system/, constant/ without the mesh, 0/ as "
                           "the solve ran them); no logs or timings: its bytes, "
                           "hence the metrics step's cache key, depend only on the case and params",
                "logs": "the OpenFOAM logs of the solve (log.simpleFoam, log.pimpleFoam.scalar ...; no step "
                        "reads them)",
                "timings": "timings.json: wall seconds per phase, seconds and CPU seconds per iteration and "
                           "scalar step, ranks (no step reads it)"},
       resources="mpi")
def solve_stage(ctx: StageContext, params: SolveParams) -> dict[str, Path]:
    """simpleFoam (k-epsilon, SIMPLEC) then the passive scalar C on the frozen flow."""
    from roomflow.solve.solve_case import load_timings, solve_case

    results, logs = ctx.output_path("results"), ctx.output_path("logs")
    for folder in (results, logs):
        if folder.exists():
            shutil.rmtree(folder)
    timings_path = ctx.output_path("timings.json")
    info = solve_case(ctx.inputs["case"], params, ctx.work_dir / "solve_work", results, ctx.progress,
                      logs_dir=logs, timings_path=timings_path)
    walls = load_timings(timings_path).wall_seconds
    ctx.figures.update(cells=info["cells"], supply_flow_m3s=info["supply_flow_m3s"],
                       simple_seconds=walls["simple"], scalar_seconds=walls["scalar"],
                       final_residuals=info["final_residuals"], converged=info["convergence"]["converged"],
                       simple_iterations=info["simple_iterations"])
    return {"results": results, "logs": logs, "timings": timings_path}
