"""Build the capture-to-metrics PipelineSpec from a RunConfig."""

from __future__ import annotations

from roomflow.core.runs.config import PIPELINE_STAGES, RunConfig
from roomflow.core.runner import PipelineSpec, Step


def config_step_id(stage: str, configuration: str) -> str:
    return f"{stage}-{configuration}"


def build_pipeline(config: RunConfig, has_truth: bool) -> PipelineSpec:
    """Steps ingest -> sfm -> nerf -> segment -> lift -> instance -> fit (-> evaluate) ->
    mesh/solve per configuration -> metrics, cut after ``config.until``."""
    last = PIPELINE_STAGES.index(config.until) if config.until else len(PIPELINE_STAGES) - 1
    wanted = set(PIPELINE_STAGES[: last + 1])
    p = config.stage_params
    steps = [
        Step(id="ingest", stage="ingest", inputs={"capture": "@capture"}, params=p("ingest")),
        Step(id="sfm", stage="sfm", inputs={"frames": "ingest.frames", "capture": "@capture"}, params=p("sfm")),
        Step(id="nerf", stage="nerf", inputs={"cameras": "sfm.cameras", "views": "sfm.views", "sparse": "sfm.sparse",
                                              "capture": "@capture",  # views re-cut or pairs cut from the frames:
                                              **({"frames": "ingest.frames"} if _nerf_uses_frames(config) else {})},
             params=p("nerf")),
        Step(id="segment", stage="segment", inputs={"cameras": "sfm.cameras", "views": "sfm.views",
                                                    "capture": "@capture"}, params=p("segment")),
        Step(id="lift", stage="lift", inputs={"cloud": "nerf.cloud", "cameras": "sfm.cameras",
                                              "masks": "segment.masks"}, params=p("lift")),
        Step(id="instance", stage="instance", inputs={"lifted": "lift.lifted"}, params=p("instance")),
        Step(id="fit", stage="fit", inputs={"instances": "instance.instances", "cloud": "nerf.cloud"}, params=p("fit")),
    ]
    steps = [step for step in steps if step.stage in wanted]
    if has_truth and "fit" in wanted:
        steps.append(Step(id="evaluate", stage="evaluate", inputs={"truth": "@truth", "pred": "fit.scene"},
                          params=p("evaluate")))
    if "mesh" in wanted:
        last_cfd = "metrics" if "metrics" in wanted else ("solve" if "solve" in wanted else "mesh")
        steps += config_cfd_steps(config, "fit.scene", until=last_cfd)
    return PipelineSpec(steps=steps)


def config_cfd_steps(config: RunConfig, scene_source: str, until: str = "metrics") -> list[Step]:
    """The run config's mesh/solve/metrics steps for every configuration, the one place a run config
    becomes CFD steps (a capture run, a scene submitted to the fleet): the mesh preset, ``thermal``
    (``with_thermal``) and ``mesh_convergence`` (``with_gci``) applied."""
    p = config.stage_params
    return cfd_steps(scene_source, config.configurations, {**p("mesh"), "preset": config.mesh_preset},
                     with_thermal(p("solve"), config.thermal), with_gci(p("metrics"), config), until=until)


def _nerf_uses_frames(config: RunConfig) -> bool:
    """The dense stage reads the ingest frames: views re-cut at ``view_size_px``, or the multiview backend's
    rectified pairs (cut from the 360 frames)."""
    return bool(config.stage_params("nerf").get("view_size_px")) or config.resolved_backends().get("nerf") == "multiview"


#: base cell of each mesh preset, m (as roomflow.mesh.build.PRESETS; the core names no stage's code)
PRESET_BASE_CELL_M = {"default": 0.08, "coarse": 0.2}


def with_gci(metrics_params: dict, config: RunConfig) -> dict:
    """``metrics_params`` with ``gci_t50`` per configuration read from ``config.mesh_convergence``
    (InputError for a file that is not one, or whose finest mesh is not this run's: other preset or
    base cell; `roomflow validate mesh --base-cell` = this run's base cell x ratio^2 makes it so)."""
    if not config.mesh_convergence:
        return dict(metrics_params)
    import json
    from pathlib import Path

    from roomflow.core.errors import InputError

    gci = dict(metrics_params.get("gci_t50", {}))
    for name in config.mesh_convergence:
        try:
            summary = json.loads(Path(name).read_text())
            preset, configuration, value = summary["preset"], summary["configuration"], summary["t50_volume_gci"]
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise InputError(f"mesh_convergence {name}: not a `roomflow validate mesh` mesh_convergence.json ({error})",
                             hint="run roomflow validate mesh --scene SCENE --configuration NAME --out DIR "
                                  "and name DIR/mesh_convergence.json") from None
        if preset != config.mesh_preset:
            raise InputError(f"mesh_convergence {name}: validated the {preset!r} preset, this run meshes "
                             f"{config.mesh_preset!r}", hint=f"re-run roomflow validate mesh --preset {config.mesh_preset}")
        base = config.params.get("mesh", {}).get("base_cell_m") or PRESET_BASE_CELL_M.get(config.mesh_preset)
        finest = summary["runs"][0]["base_cell_m"] if summary.get("runs") else None
        if base is None or finest is None or abs(finest / base - 1) > 1e-3:
            ratio = summary.get("refinement_ratio", 1.45)
            raise InputError(f"mesh_convergence {name}: its finest mesh has a {finest} m base cell, this run's {base} m "
                             "(the GCI holds for the finest mesh of the three)",
                             hint=f"re-run roomflow validate mesh --preset {config.mesh_preset} --ratio {ratio} "
                                  f"--base-cell {round(base * ratio ** 2, 6) if base else 'B'}")
        if value is not None:
            gci[configuration] = value
    return {**metrics_params, "gci_t50": gci}


def with_thermal(solve_params: dict, thermal: bool) -> dict:
    """``solve_params`` with ``thermal.enabled`` on when ``thermal`` (``--thermal``), else as they are."""
    if not thermal:
        return dict(solve_params)
    return {**solve_params, "thermal": {**solve_params.get("thermal", {}), "enabled": True}}


def cfd_steps(scene_source: str, configurations: list[str], mesh_params: dict, solve_params: dict,
              metrics_params: dict | None = None, until: str = "metrics") -> list[Step]:
    """mesh-<name> and solve-<name> per configuration, then one metrics step comparing them all;
    ``scene_source`` is where the scene comes from ('fit.scene' or '@scene'); ``until`` is mesh,
    solve or metrics. A thermal solve (``thermal.enabled``) meshes castellated (``snap`` false unless
    given): the buoyant solver diverges on snapped furniture cells."""
    steps = []
    if (solve_params.get("thermal") or {}).get("enabled"):
        mesh_params = {"snap": False, **mesh_params}
    for name in configurations:
        mesh_id = config_step_id("mesh", name)
        steps.append(Step(id=mesh_id, stage="mesh", inputs={"scene": scene_source},
                          params={**mesh_params, "configuration": name}))
        if until != "mesh":
            steps.append(Step(id=config_step_id("solve", name), stage="solve", inputs={"case": f"{mesh_id}.case"},
                              params=dict(solve_params)))
    if until == "metrics":
        inputs = {f"results:{name}": f"{config_step_id('solve', name)}.results" for name in configurations}
        steps.append(Step(id="metrics", stage="metrics", inputs={**inputs, "scene": scene_source},
                          params=dict(metrics_params or {})))
    return steps
