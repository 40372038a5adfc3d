"""``roomflow validate mesh``: mesh error of a scene configuration by Roache's GCI on three meshes.

Three systematically refined meshes of one configuration: the preset's base cell h0 and
h0 / r, h0 / r^2 with every refinement level kept, so every cell shrinks by r (default 1.45:
Celik et al. ask for at least 1.3, and snappy's fixed levels leave the effective ratio from the
cell counts lower, 1.24 for a base ratio of 1.33 on the tiny room). Runs the registered ``mesh``, ``solve`` and ``metrics``
stages through :func:`roomflow.core.runner.run_pipeline` (the product's own figures, cached like
any run), then :func:`roomflow.solve.gci.grid_convergence` on t50 at every monitor and of the
room average, the room mean age of air and the air change efficiency. The representative cell
size is (V / N)^(1/3) of each mesh, so the ratios reported are the ones the meshes really have.
Writes ``mesh_convergence.json`` (:class:`MeshConvergence`), metrics.json and report.html.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from pydantic import BaseModel, Field

from roomflow.core.contracts.metrics import ConfigurationMetrics, MetricsReport
from roomflow.core.errors import InputError
from roomflow.solve.gci import GridConvergence, grid_convergence

log = logging.getLogger("roomflow.solve.validate_mesh")
GCI_TARGET = 0.05


class MeshRun(BaseModel):
    label: str
    base_cell_m: float
    cells: int
    volume_m3: float
    converged: bool | None
    iterations: int | None
    mesh_seconds: float
    solve_seconds: float


class MeshConvergence(BaseModel):
    scene: str
    configuration: str
    preset: str
    refinement_ratio: float = Field(description="requested base-cell ratio between successive meshes")
    runs: list[MeshRun] = Field(description="finest first")
    quantities: list[GridConvergence]
    gci_target: float = GCI_TARGET
    t50_volume_gci: float | None = Field(description="GCI_fine of the room-average t50: what the report states")
    meets_target: bool | None = Field(description="t50 GCI (room and every monitor) <= the target on the finest mesh")
    notes: list[str] = Field(default_factory=list)


def _quantities(run: ConfigurationMetrics) -> dict[str, float | None]:
    values: dict[str, float | None] = {f"t50 at {m.monitor_id} (s)": m.t50_s for m in run.monitors}
    values["t50 room average (s)"] = run.volume_average.t50_s
    values["room mean age (s)"] = run.room_mean_age_s
    values["air change efficiency"] = run.air_change_efficiency
    return values


def mesh_convergence(scene_path: Path, out_dir: Path, configuration: str = "empty", preset: str = "coarse",
                     ratio: float = 1.45, base_cell_m: float | None = None, solve_params: dict | None = None,
                     store_path: Path | None = None) -> MeshConvergence:
    """Mesh, solve and compare three refinements; write ``mesh_convergence.json`` into ``out_dir``."""
    from roomflow.core.runner import PipelineSpec, Step, run_pipeline
    from roomflow.core.store import open_store

    if not Path(scene_path).is_file():
        raise InputError(f"validate mesh: scene {scene_path} does not exist",
                         hint="pass a scene.json (e.g. one written by `roomflow synth`)")
    if ratio < 1.3:
        raise InputError(f"validate mesh: refinement ratio {ratio} is below 1.3",
                         hint="Celik et al. (2008) ask for r >= 1.3; use --ratio 1.33 or more")
    if base_cell_m is None:
        base_cell_m = {"coarse": 0.2, "default": 0.08}.get(preset)
        if base_cell_m is None:
            raise InputError(f"validate mesh: unknown preset {preset!r}", hint="use coarse or default, or --base-cell")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    store = open_store(store_path or out_dir / "store")
    sizes = [base_cell_m / ratio**k for k in (2, 1, 0)]  # finest first
    labels = [f"h{k + 1}" for k in range(3)]
    steps = []
    for label, size in zip(labels, sizes):
        steps.append(Step(id=f"mesh_{label}", stage="mesh", inputs={"scene": "@scene"},
                          params={"configuration": configuration, "preset": preset, "base_cell_m": round(size, 6)}))
        steps.append(Step(id=f"solve_{label}", stage="solve", inputs={"case": f"mesh_{label}.case"},
                          params=dict(solve_params or {})))
    steps.append(Step(id="metrics", stage="metrics", params={"baseline_configuration": labels[0]},
                      inputs={**{f"results:{label}": f"solve_{label}.results" for label in labels}, "scene": "@scene"}))
    manifest = run_pipeline(PipelineSpec(steps=steps), store, given={"scene": store.put_file(scene_path)},
                            manifest_path=out_dir / "manifest.json")
    metrics_path = store.materialize(manifest.output("metrics", "metrics"), out_dir / "metrics.json")
    store.materialize(manifest.output("metrics", "report"), out_dir / "report.html")
    report = MetricsReport.model_validate_json(Path(metrics_path).read_text())
    seconds = {record.step: record.result.wall_seconds for record in manifest.steps}
    runs_metrics = [report.configurations[label] for label in labels]
    runs = [MeshRun(label=label, base_cell_m=size, cells=run.cells or 0, volume_m3=run.volume_m3,
                    converged=run.convergence.converged if run.convergence else None,
                    iterations=run.convergence.iterations if run.convergence else None,
                    mesh_seconds=seconds.get(f"mesh_{label}", 0.0), solve_seconds=seconds.get(f"solve_{label}", 0.0))
            for label, size, run in zip(labels, sizes, runs_metrics)]
    notes = []
    cells = tuple(run.cells for run in runs)
    volumes = tuple(run.volume_m3 for run in runs)
    quantities = []
    per_run = [_quantities(run) for run in runs_metrics]
    for name in per_run[0]:
        values = tuple(q.get(name) for q in per_run)
        if any(v is None for v in values):
            notes.append(f"{name}: not reached on every mesh, no GCI")
            continue
        quantities.append(grid_convergence(name, cells, volumes, values))  # type: ignore[arg-type]
    for quantity in quantities:
        if quantity.r21 < 1.3 or quantity.r32 < 1.3:
            notes.append(f"effective refinement ratios {quantity.r21:.2f} / {quantity.r32:.2f} from the cell counts are "
                         "below 1.3 (snapping and fixed surface levels refine less than the base cell)")
            break
    if any(run.converged is False for run in runs):
        notes.append("a solve did not converge: its GCI mixes iteration and discretisation error")
    t50 = [q for q in quantities if q.quantity.startswith("t50")]
    room = next((q.gci_fine for q in t50 if q.quantity.startswith("t50 room")), None)
    meets = None if not t50 or any(q.gci_fine is None for q in t50) else all(q.gci_fine <= GCI_TARGET for q in t50)
    summary = MeshConvergence(scene=str(scene_path), configuration=configuration, preset=preset, refinement_ratio=ratio,
                              runs=runs, quantities=quantities, t50_volume_gci=room, meets_target=meets, notes=notes)
    (out_dir / "mesh_convergence.json").write_text(summary.model_dump_json(indent=1))
    return summary


def summary_lines(summary: MeshConvergence) -> list[str]:
    """The printed table: meshes, then per quantity phi1..3, p, phi_ext, e_a, GCI."""
    lines = [f"mesh convergence, {summary.configuration} ({summary.preset} preset, r = {summary.refinement_ratio})"]
    for run in summary.runs:
        state = "-" if run.converged is None else ("converged" if run.converged else "NOT converged")
        lines.append(f"  {run.label}: base {run.base_cell_m:.4f} m, {run.cells} cells, {state} in {run.iterations} "
                     f"iterations, mesh {run.mesh_seconds:.0f} s, solve {run.solve_seconds:.0f} s")
    lines.append(f"  {'quantity':<26}{'phi1':>9}{'phi2':>9}{'phi3':>9}{'r21':>6}{'r32':>6}{'p':>6}{'phi_ext':>9}"
                 f"{'e_a21':>8}{'GCI21':>8}")

    def fmt(value: Any, spec: str) -> str:
        width = int(spec.split(".")[0])
        return "-".rjust(width) if value is None else format(value, spec)

    for q in summary.quantities:
        lines.append(f"  {q.quantity:<26}{q.values[0]:9.4g}{q.values[1]:9.4g}{q.values[2]:9.4g}{q.r21:6.2f}{q.r32:6.2f}"
                     f"{fmt(q.observed_order, '6.2f')}{fmt(q.extrapolated, '9.4g')}{100 * q.approximate_error:7.2f}%"
                     f"{fmt(None if q.gci_fine is None else 100 * q.gci_fine, '7.2f')}%"
                     + (" oscillatory" if q.oscillatory else "") + (" (conservative: Fs 3)" if q.conservative else ""))
    verdict = {None: "GCI not formed for every t50", True: "met", False: "NOT met"}[summary.meets_target]
    lines.append(f"  t50 GCI <= {100 * summary.gci_target:.0f}% on the finest mesh: {verdict}")
    lines += [f"  note: {note}" for note in summary.notes]
    return lines
