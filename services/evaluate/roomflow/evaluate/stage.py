"""The ``evaluate`` stage: accuracy of a predicted scene.json against the true one."""

from __future__ import annotations

from pathlib import Path

from roomflow.evaluate.load import load_scene
from roomflow.evaluate.scoring import EvaluateParams, evaluate_scenes
from roomflow.core.stages import StageContext, stage


@stage("evaluate", version="1", params=EvaluateParams,
       inputs={"truth": "true scene.json", "pred": "predicted scene.json"},
       outputs={"evaluation": "EvaluationReport JSON"})
def evaluate(ctx: StageContext, params: EvaluateParams) -> dict[str, Path]:
    """Match predicted to true objects per category and report count, pose, size, shell and patch errors."""
    report = evaluate_scenes(load_scene(ctx.inputs["truth"], "truth"), load_scene(ctx.inputs["pred"], "pred"), params)
    path = ctx.output_path("evaluation.json")
    path.write_text(report.model_dump_json(indent=1))
    for name, score in report.categories.items():
        ctx.figures[f"{name}_count_error"] = score.count_error
        ctx.figures[f"{name}_recall"] = score.recall
        ctx.figures[f"{name}_centre_median_cm"] = score.centre_error_cm.median
    ctx.figures["shell_max_error_pct"] = report.shell.max_abs_error_pct
    ctx.log.info("evaluation:\n%s", report.table())
    return {"evaluation": path}
