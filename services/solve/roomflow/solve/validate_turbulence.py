"""``roomflow validate turbulence``: t50 spread across RANS models for one room configuration.

Runs the registered stages through :func:`roomflow.core.runner.run_pipeline`: one ``mesh`` step,
one ``solve`` step per turbulence model (kEpsilon, realizableKE, kOmegaSST), and one
``metrics`` step over all of them (inputs results:<model>), so the figures are exactly the
product's. Writes ``turbulence_sensitivity.json`` (:class:`TurbulenceSensitivity`), the
metrics report and metrics.json into the output folder.
"""

from __future__ import annotations

import logging
import statistics
from pathlib import Path
from typing import Any

from pydantic import BaseModel, Field

from roomflow.core.errors import InputError
from roomflow.core.contracts.metrics import MetricsReport
from roomflow.core.foam import TURBULENCE_MODELS

log = logging.getLogger("roomflow.solve.validate_turbulence")


class MonitorSpread(BaseModel):
    monitor_id: str = Field(description="a scene monitor, or 'volume' for the room average")
    t50_s: dict[str, float | None] = Field(description="turbulence model -> t50, s")
    t50_min_s: float | None
    t50_max_s: float | None
    t50_relative_spread: float | None = Field(description="(max - min) / mean over the models that reached t50")


class TurbulenceSensitivity(BaseModel):
    scene: str
    configuration: str
    mesh_params: dict[str, Any]
    solve_params: dict[str, Any]
    models: list[str]
    cells: int | None
    spreads: list[MonitorSpread]
    mean_age_s: dict[str, float | None] = Field(description="model -> room mean age, s")
    mass_balance_ok: bool
    wall_seconds: dict[str, float] = Field(description="step id -> seconds")


def t50_spreads(report: MetricsReport) -> list[MonitorSpread]:
    """Per monitor (and the volume average): t50 of every model, min, max, relative spread."""
    by_monitor: dict[str, dict[str, float | None]] = {}
    for row in report.what_if:
        by_monitor.setdefault(row.monitor_id, {})[row.configuration] = row.t50_s
    spreads = []
    for monitor_id, values in by_monitor.items():
        reached = [v for v in values.values() if v is not None]
        spread = (max(reached) - min(reached)) / statistics.fmean(reached) if len(reached) >= 2 else None
        spreads.append(MonitorSpread(monitor_id=monitor_id, t50_s=values, t50_min_s=min(reached, default=None),
                                     t50_max_s=max(reached, default=None), t50_relative_spread=spread))
    return spreads


def turbulence_sensitivity(scene_path: Path, out_dir: Path, configuration: str = "empty",
                           models: tuple[str, ...] = TURBULENCE_MODELS, mesh_params: dict | None = None,
                           solve_params: dict | None = None, store_path: Path | None = None) -> TurbulenceSensitivity:
    """Mesh once, solve with each model, compute metrics; write the summary into ``out_dir``."""
    from roomflow.core.runner import PipelineSpec, Step, run_pipeline
    from roomflow.core.store import open_store

    if not Path(scene_path).is_file():
        raise InputError(f"validate turbulence: scene {scene_path} does not exist",
                         hint="pass a scene.json (e.g. one written by `roomflow synth`)")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    store = open_store(store_path or out_dir / "store")
    mesh_params = {"configuration": configuration, **(mesh_params or {})}
    solve_params = dict(solve_params or {})
    steps = [Step(id="mesh", stage="mesh", inputs={"scene": "@scene"}, params=mesh_params)]
    steps += [Step(id=f"solve_{model}", stage="solve", inputs={"case": "mesh.case"},
                   params={**solve_params, "turbulence_model": model}) for model in models]
    steps.append(Step(id="metrics", stage="metrics",
                      inputs={**{f"results:{model}": f"solve_{model}.results" for model in models}, "scene": "@scene"},
                      params={"baseline_configuration": models[0]}))
    manifest = run_pipeline(PipelineSpec(steps=steps), store, given={"scene": store.put_file(scene_path)},
                            manifest_path=out_dir / "manifest.json")
    metrics_path = store.materialize(manifest.output("metrics", "metrics"), out_dir / "metrics.json")
    store.materialize(manifest.output("metrics", "report"), out_dir / "report.html")
    report = MetricsReport.model_validate_json(Path(metrics_path).read_text())
    cells = next((run.cells for run in report.configurations.values()), None)
    summary = TurbulenceSensitivity(
        scene=str(scene_path), configuration=configuration, mesh_params=mesh_params, solve_params=solve_params,
        models=list(models), cells=cells, spreads=t50_spreads(report),
        mean_age_s={name: run.room_mean_age_s for name, run in report.configurations.items()},
        mass_balance_ok=report.mass_balance_ok,
        wall_seconds={record.step: record.result.wall_seconds for record in manifest.steps})
    (out_dir / "turbulence_sensitivity.json").write_text(summary.model_dump_json(indent=1))
    return summary
