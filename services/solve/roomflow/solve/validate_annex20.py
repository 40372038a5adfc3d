"""``roomflow validate annex20``: the refinement series, profiles as CSV, plots, RMSE summary.

Writes into the output folder, per mesh and station, ``profile_<mesh>_x<x/H>.csv`` (columns
y_over_h, ux_over_uin), ``annex20_x<x/H>.png`` (every mesh against the measurement),
``summary.json`` (:class:`Annex20Summary`) and ``summary.html``; the OpenFOAM cases stay
under ``cases/<mesh>/`` with their logs.
"""

from __future__ import annotations

import base64
import html
import logging
from pathlib import Path

import numpy as np
from pydantic import BaseModel, Field

from roomflow.core.progress import Progress
from roomflow.solve.annex20 import MESHES, STATIONS, Annex20Params, Annex20Run, mesh_spec, profile_rmse, run_annex20
from roomflow.solve.annex20_reference import measured_profile

log = logging.getLogger("roomflow.solve.validate_annex20")
RMSE_TARGET = 0.05  # issue 17: RMSE of U_x / U_in at most 0.05 at x / H = 1 and 2, one set of inlet conditions


class MeshResult(BaseModel):
    mesh: str
    cells: int
    iterations: int
    converged: bool
    final_residuals: dict[str, float]
    max_wall_y_plus: float | None
    rmse: dict[str, float] = Field(description="station (x1.0, x2.0) -> RMSE of U_x/U_in against the LDA measurement")
    change_vs_previous_mesh: dict[str, float] = Field(
        default_factory=dict, description="x/H -> RMS difference of the profile from the next coarser mesh")
    wall_seconds: dict[str, float]
    seconds_per_cell_iteration: float | None


class Annex20Summary(BaseModel):
    case: str = "IEA Annex 20 two-dimensional test case (Nielsen 1990)"
    params: Annex20Params
    inlet_k: float = Field(description="m^2/s^2")
    inlet_epsilon: float = Field(description="m^2/s^3")
    reynolds: float
    rmse_target: float = RMSE_TARGET
    meshes: list[MeshResult]
    meets_target: bool = Field(description="the finest mesh run meets the RMSE target at every station")


def _station_tag(station: float) -> str:
    return f"x{station:.1f}"


def write_profile_csv(path: Path, y_over_h: np.ndarray, ux_over_uin: np.ndarray) -> Path:
    np.savetxt(path, np.column_stack([y_over_h, ux_over_uin]), delimiter=",", fmt="%.6f",
               header="y_over_h,ux_over_uin", comments="")
    return path


def plot_station(path: Path, station: float, runs: list[Annex20Run], rmse: dict[str, dict[str, float]]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.8, 5.6), dpi=110)
    for run in runs:
        y, u = run.profiles[station]
        ax.plot(u, y, label=f"{run.mesh} ({run.cells} cells, RMSE {rmse[run.mesh][_station_tag(station)]:.3f})")
    my, mu = measured_profile(station)
    ax.plot(mu, my, "ko", ms=4, label="measured (LDA, Aalborg)")
    ax.axvline(0, color="grey", lw=0.5)
    ax.set(xlabel="U_x / U_in", ylabel="y / H", ylim=(0, 1), title=f"Annex 20, x/H = {station:.1f}")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _summary_html(summary: Annex20Summary, plots: list[Path]) -> str:
    def row(m: MeshResult) -> str:
        cells = [m.mesh, m.cells, m.iterations, "yes" if m.converged else "NO",
                 *(f"{m.rmse[_station_tag(s)]:.4f}" for s in STATIONS),
                 "-" if m.max_wall_y_plus is None else f"{m.max_wall_y_plus:.1f}", f"{m.wall_seconds.get('simpleFoam', 0):.1f}"]
        return "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"

    header = ["mesh", "cells", "iterations", "converged", *(f"RMSE x/H={s:g}" for s in STATIONS), "max wall y+",
              "simpleFoam s"]
    rows = "<tr>" + "".join(f"<th>{h}</th>" for h in header) + "</tr>" + "".join(row(m) for m in summary.meshes)
    images = "".join(f'<img alt="{p.stem}" src="data:image/png;base64,{base64.b64encode(p.read_bytes()).decode()}">'
                     for p in plots)
    verdict = "meets" if summary.meets_target else "MISSES"
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>Annex 20 validation</title></head><body>"
            f"<h1>{html.escape(summary.case)}</h1><p>{summary.params.geometry} geometry, Re = {summary.reynolds:.0f}, "
            f"{summary.params.turbulence_model}, inlet Tu {summary.params.inlet_turbulence_intensity:.0%}, "
            f"l = {summary.params.inlet_length_scale_over_slot:g} h, walls {summary.params.wall_nut}. "
            f"Finest mesh {verdict} the target RMSE &le; {summary.rmse_target} at x/H = "
            f"{' and '.join(f'{s:g}' for s in STATIONS)} (same inlet conditions at both).</p>"
            f"<table border=1>{rows}</table>{images}</body></html>")


def validate_annex20(out_dir: Path, meshes: list[str], params: Annex20Params | None = None,
                     progress: Progress | None = None) -> Annex20Summary:
    """Run ``meshes`` (coarse..fine order) and write the CSVs, plots and summary into ``out_dir``."""
    params = params or Annex20Params()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs: list[Annex20Run] = []
    results: list[MeshResult] = []
    ordered = [m for m in MESHES if m in meshes]
    for mesh in ordered:
        log.info("annex20: %s mesh (%d cells)", mesh, mesh_spec(mesh, params).cells)
        run = run_annex20(out_dir / "cases" / mesh, mesh, params, progress=progress)
        for station in STATIONS:
            write_profile_csv(out_dir / f"profile_{mesh}_{_station_tag(station)}.csv", *run.profiles[station])
        change = {}
        if runs:
            previous = runs[-1]
            for station in STATIONS:
                (y0, u0), (y1, u1) = previous.profiles[station], run.profiles[station]
                change[_station_tag(station)] = float(np.sqrt(np.mean((np.interp(y1, y0, u0) - u1) ** 2)))
        per_cell = (run.wall_seconds["simpleFoam"] / (run.cells * run.iterations)) if run.iterations else None
        results.append(MeshResult(mesh=mesh, cells=run.cells, iterations=run.iterations, converged=run.converged,
                                  final_residuals=run.final_residuals, max_wall_y_plus=run.max_y_plus,
                                  rmse={_station_tag(s): profile_rmse(*run.profiles[s], *measured_profile(s)) for s in STATIONS},
                                  change_vs_previous_mesh=change,
                                  wall_seconds=run.wall_seconds, seconds_per_cell_iteration=per_cell))
        runs.append(run)
        log.info("annex20: %s RMSE %s after %d iterations", mesh, results[-1].rmse, run.iterations)
    rmse = {r.mesh: r.rmse for r in results}
    plots = [plot_station(out_dir / f"annex20_{_station_tag(s)}.png", s, runs, rmse) for s in STATIONS]
    summary = Annex20Summary(params=params, inlet_k=params.inlet_k, inlet_epsilon=params.inlet_epsilon,
                             reynolds=params.reynolds, meshes=results,
                             meets_target=bool(results) and max(results[-1].rmse.values()) <= RMSE_TARGET)
    (out_dir / "summary.json").write_text(summary.model_dump_json(indent=1))
    (out_dir / "summary.html").write_text(_summary_html(summary, plots))
    return summary
