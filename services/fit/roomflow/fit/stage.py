"""The ``fit`` stage: instance clouds + the levelled room cloud -> scene.json (+ STLs, summary)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from roomflow.core.contracts.scene import Scene
from roomflow.core.errors import InputError
from roomflow.fit.instances_io import load_instances, upstream_warnings
from roomflow.fit.fit_scene import FitParams, FitReport, fit_scene
from roomflow.fit.shell import fit_shell
from roomflow.core.formats.cloud import open_cloud, xyz_of
from roomflow.core.stages import StageContext, stage


def summary_of(scene: Scene, report: FitReport) -> dict:
    """counts per category, flagged objects, per-step counts, timings, and a printable table."""
    counts: dict[str, int] = {}
    for obj in scene.objects:
        counts[obj.category] = counts.get(obj.category, 0) + 1
    counts["vent_supply"] = len(scene.supply_patches)
    counts["vent_exhaust"] = len(scene.exhaust_patches)
    counts["occupants"] = len(scene.occupants)
    flagged = [{"id": o.id, "category": o.category, "fitness": o.fitness, "flags": o.flags}
               for o in scene.objects if set(o.flags) & {"low_confidence", "split", "duplicate_merged", "facing_unclear",
                                                               "facing_from_neighbours", "recovered"}]
    lines = ["category      count  low_confidence", "------------  -----  --------------"]
    for category in sorted({o.category for o in scene.objects}):
        low = sum("low_confidence" in o.flags for o in scene.objects if o.category == category)
        lines.append(f"{category:<12}  {counts[category]:>5}  {low:>14}")
    lines.append(f"{'vent supply':<12}  {counts['vent_supply']:>5}")
    lines.append(f"{'vent exhaust':<12}  {counts['vent_exhaust']:>5}")
    return {"counts": counts, "flagged": flagged, "steps": report.steps,
            "timings_s": {k: round(v, 4) for k, v in report.timings_s.items()},
            "shell": scene.shell.model_dump(), "table": "\n".join(lines)}


def missing_furniture(scene: Scene, instances: dict) -> list[str]:
    """One line per furniture category (chair, table) the scene has no object of, with what fit got."""
    lines = []
    for category in ("chair", "table"):
        if not any(o.category == category for o in scene.objects):
            got = instances.get(category)
            fragments = len(got.fragments) if got is not None else 0
            lines.append(f"fit: the scene has no {category} ({fragments} {category} fragments reached fit); "
                         f"add them in the editor or re-capture with denser frames")
    return lines


def write_stls(scene: Scene, folder: Path) -> Path:
    """One STL per object (room frame) and furniture.stl with all of them."""
    import trimesh

    from roomflow.core import assets

    folder.mkdir(parents=True, exist_ok=True)
    meshes = []
    for obj in scene.objects:
        mesh = assets.object_mesh(obj)
        mesh.export(folder / f"{obj.id}.stl")
        meshes.append(mesh)
    if meshes:
        trimesh.util.concatenate(meshes).export(folder / "furniture.stl")
    return folder


def _significant(value, digits: int = 12):
    """``value`` (JSON data) with every float to ``digits`` significant digits: multi-threaded BLAS sums
    leave the last bits of a PCA size or an ICP pose differing from run to run (a bus worker's scene once
    differed from the in-process one at 1e-16), and the scene's bytes are the mesh and evaluate steps'
    cache keys."""
    if isinstance(value, float):
        return float(f"{value:.{digits}g}")
    if isinstance(value, dict):
        return {key: _significant(item, digits) for key, item in value.items()}
    if isinstance(value, list):
        return [_significant(item, digits) for item in value]
    return value


@stage("fit", version="28", params=FitParams,
       inputs={"instances": "instance folder: <category>.npz + instances.json",
               "cloud": "the whole levelled dense cloud (room frame, metres), for the shell",
               "capture_meta": "optional capture manifest / metadata (name)"},
       optional_inputs=("capture_meta",),
       outputs={"scene": "scene.json (roomflow.core.contracts.scene.Scene)",
                "summary": "JSON: counts per category, flagged objects, timings",
                "stl": "folder: one STL per object + furniture.stl (write_stl)"})
def fit(ctx: StageContext, params: FitParams) -> dict[str, Path]:
    """Heal, size, fit and de-duplicate instances into an editable scene with shell, vents, monitors."""
    started = time.perf_counter()
    instances = load_instances(ctx.inputs["instances"], recover=params.recover_dropped)
    cloud = open_cloud(ctx.inputs["cloud"])
    if len(cloud) == 0:
        raise InputError("fit: the room cloud is empty", hint="pass the dense stage's levelled cloud as 'cloud'")
    step = max(1, len(cloud) // 3_000_000)
    xyz = xyz_of(np.asarray(cloud[::step]))
    ctx.progress.report(0.02, "room shell")
    shell_started = time.perf_counter()
    shell = fit_shell(xyz).shell
    shell_time = time.perf_counter() - shell_started
    name = ""
    if ctx.has_input("capture_meta"):
        meta_path = Path(ctx.inputs["capture_meta"])
        meta_path = meta_path / "capture.json" if meta_path.is_dir() else meta_path
        try:
            name = str(json.loads(meta_path.read_text()).get("name", ""))
        except (OSError, json.JSONDecodeError, AttributeError):
            ctx.log.warning("fit: capture_meta %s is not readable JSON; ignored", meta_path)
    scene, report = fit_scene(instances, shell, params, ctx.progress, name=name)
    warnings = upstream_warnings(ctx.inputs["instances"]) + missing_furniture(scene, instances)
    scene = scene.model_copy(update={"warnings": warnings})
    for line in warnings:
        ctx.log.warning("%s", line)
    report.timings_s["shell"] = shell_time
    report.timings_s["total"] = time.perf_counter() - started
    summary = summary_of(scene, report)
    scene_path = ctx.output_path("scene.json")
    scene_path.write_text(json.dumps(_significant(scene.model_dump(mode="json")), indent=1))
    summary_path = ctx.output_path("summary.json")
    summary_path.write_text(json.dumps(summary, indent=1))
    ctx.log.info("fit summary\n%s", summary["table"])
    ctx.figures.update({f"count_{k}": v for k, v in summary["counts"].items()})
    ctx.figures["fit_time_s"] = round(report.timings_s["total"], 3)
    ctx.figures["low_confidence"] = sum("low_confidence" in o.flags for o in scene.objects)
    # which rule cut the objects that came from a split fragment (roomflow.fit.rows)
    ctx.figures["split_at_gaps"] = sum("split_gaps" in o.flags for o in scene.objects)
    ctx.figures["split_by_pitch"] = sum("split_pitch" in o.flags for o in scene.objects)
    ctx.figures["warnings"] = len(warnings)
    outputs = {"scene": scene_path, "summary": summary_path}
    if params.write_stl:
        outputs["stl"] = write_stls(scene, ctx.output_path("stl"))
    return outputs
