"""The ``solve`` stage: a meshed case -> steady RANS + frozen-flow scalar decay -> ``results``."""

from __future__ import annotations

import shutil
from pathlib import Path

from roomflow.solve.solve_case import SolveParams
from roomflow.core.stages import StageContext, stage


@stage("solve", version="3", params=SolveParams, inputs={"case": "meshed case folder from the mesh stage"},
       outputs={"results": "folder: case_info.json, probes.csv, volume_average.csv, outlet_flux.csv, "
                           "slice_horizontal.csv, slice_vertical.csv (x y z Ux Uy Uz age_s), residuals.csv, "
                           "fields/ (solved U p nut k epsilon age, gzipped), logs/"},
       resources="mpi")
def solve_stage(ctx: StageContext, params: SolveParams) -> dict[str, Path]:
    """simpleFoam (k-epsilon, SIMPLEC) then the passive scalar C on the frozen flow."""
    from roomflow.solve.solve_case import solve_case

    results = ctx.output_path("results")
    if results.exists():
        shutil.rmtree(results)
    info = solve_case(ctx.inputs["case"], params, ctx.work_dir / "solve_work", results, ctx.progress)
    ctx.figures.update(cells=info["cells"], supply_flow_m3s=info["supply_flow_m3s"],
                       simple_seconds=info["wall_seconds"]["simple"], scalar_seconds=info["wall_seconds"]["scalar"],
                       final_residuals=info["final_residuals"], converged=info["convergence"]["converged"],
                       simple_iterations=info["simple_iterations"])
    return {"results": results}
