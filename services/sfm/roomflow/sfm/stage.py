"""sfm: sampled 360 frames -> rig views, camera poses (pycolmap rig SfM or truth), levelled metric room frame."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from roomflow.core.contracts.capture import load_capture
from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.geometry.rig import RigParams
from roomflow.core.contracts.frames import load_frames_manifest
from roomflow.sfm.colmap_rig import ColmapParams, run_colmap, write_views
from roomflow.sfm.scaling import ScaleParams, metric_frame
from roomflow.core.geometry.camera_truth import fit_to_truth
from roomflow.core.params import StageParams
from roomflow.core.stages import StageContext, stage


class SfmParams(StageParams):
    backend: Literal["colmap", "oracle"] = Field(default="colmap", description=(
        "colmap: pycolmap rig SfM; oracle: the TRUE cameras of a synthetic capture (input capture)"))
    rig: RigParams = Field(default_factory=RigParams, description="virtual pinhole views per frame")
    colmap: ColmapParams = Field(default_factory=ColmapParams)
    scale: ScaleParams = Field(default_factory=ScaleParams)
    min_registered_share: float = Field(default=0.98, ge=0, le=1, description="fail below this share of views registered")
    oracle_sparse_points: int = Field(default=20000, ge=100, description="oracle: sparse points sampled from truth depth")


def frame_ranges(indices: list[int]) -> str:
    """'3-7, 12, 20-21' of sorted frame indices."""
    runs: list[list[int]] = []
    for index in sorted(indices):
        if runs and index == runs[-1][1] + 1:
            runs[-1][1] = index
        else:
            runs.append([index, index])
    return ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in runs)


def registration_shortfall(registered: int, total: int, needed: float, frame_indices: list[int],
                           posed_frames: set[int]) -> str:
    """The one line of a capture SfM could not pose enough of: the share and the frames left out."""
    missing = [index for index in frame_indices if index not in posed_frames]
    return (f"SfM registered {registered} of {total} views ({registered / max(total, 1):.0%}; at least "
            f"{needed:.0%} needed): frames {frame_ranges(missing)} did not join the model")


@stage("sfm", version="8", params=SfmParams,
       inputs={"frames": "ingest frames folder", "capture": "capture folder (truth, markers, room height; oracle)"},
       optional_inputs=("capture",),
       outputs={"cameras": "CameraSet JSON, room frame (metres)", "views": "folder of the pinhole view JPEGs",
                "sparse": "sparse points, roomflow cloud .npy, room frame", "report": "JSON quality report"})
def sfm(ctx: StageContext, params: SfmParams) -> dict[str, Path]:
    """Cut frames into rig views, pose them (pycolmap rig SfM), level and scale into the room frame."""
    frames_dir = ctx.inputs["frames"]
    manifest = load_frames_manifest(frames_dir)
    capture_dir = ctx.inputs.get("capture")
    capture = load_capture(capture_dir, required=False)
    frames = [(f.index, Path(frames_dir) / f.image) for f in manifest.frames]
    views_dir = ctx.output_path("views")
    colmap_dir = ctx.work_dir / "colmap"
    shutil.rmtree(colmap_dir, ignore_errors=True)
    write_views(frames, params.rig, views_dir, colmap_dir, track=ctx.progress.track)
    total = len(frames) * len(params.rig.rotations())
    report: dict = {"backend": params.backend, "frames": len(frames), "total_views": total,
                    "view_size_px": params.rig.size_px}
    if params.backend == "oracle":
        from roomflow.sfm.oracle import oracle_cameras

        if capture is None:
            raise InputError("sfm backend 'oracle' needs the synthetic capture as input `capture`",
                             hint="pass --in capture=<capture folder>, or use backend colmap")
        cameras, points, colors = oracle_cameras(capture, Path(capture_dir), [i for i, _ in frames], params.rig,
                                                 params.oracle_sparse_points)
        report.update(registered_views=len(cameras.views), registered_share=len(cameras.views) / total,
                      mean_reprojection_px=0.0)
    else:
        result = run_colmap([i for i, _ in frames], params.rig, colmap_dir, params.colmap,
                            report=ctx.progress.report, track=ctx.progress.track)
        registered = len(result.cameras.views)
        report.update(registered_views=registered, registered_share=registered / total,
                      mean_reprojection_px=result.mean_reprojection_px, median_features=result.median_features,
                      sparse_points=len(result.points))
        if registered < params.min_registered_share * total:
            raise InputError(registration_shortfall(registered, total, params.min_registered_share,
                                                    [i for i, _ in frames],
                                                    {v.frame_index for v in result.cameras.views}),
                             hint="capture more frames per metre of walk (ingest metres_per_frame or every_n), walk "
                                  "the missing part again, or lower sfm min_registered_share")
        ctx.progress.report(0.85, "levelling and scale")
        cameras, points, scale_report = metric_frame(result.cameras, result.points, views_dir, capture,
                                                     params.scale, ctx.log)
        colors = result.colors
        report["scale"] = scale_report
        ctx.figures.update({key: scale_report[key] for key in ("scale_disagreement", "floor_moved_m")
                            if scale_report.get(key) is not None})
    if capture is not None:
        truth = fit_to_truth(cameras, capture)
        if truth is not None:
            report["truth"] = truth
            if "scale" in report:
                true_scale = report["scale"]["applied"] * truth["fit_scale"]
                for key in ("markers", "height"):
                    value = report["scale"].get(f"{key}_scale")
                    if value:
                        report["scale"][f"{key}_scale_error"] = abs(value / true_scale - 1.0)
    cameras.stats.update({"registered_views": report["registered_views"], "total_views": total,
                          "mean_reprojection_px": report["mean_reprojection_px"], "backend": params.backend})
    cameras_path = ctx.output_path("cameras.json")
    cameras_path.write_text(cameras.model_dump_json(indent=1))
    sparse_path = ctx.output_path("sparse.npy")
    save_cloud(sparse_path, make_cloud(np.asarray(points, np.float32), colors))
    report_path = ctx.output_path("report.json")
    report_path.write_text(json.dumps(report, indent=1))
    ctx.figures.update({k: v for k, v in report.items() if isinstance(v, (int, float, str))})
    if "truth" in report:
        ctx.figures.update(centre_error_median_m=report["truth"]["centre_error_median_m"],
                           scale_error=report["truth"]["scale_error"])
    shutil.rmtree(colmap_dir, ignore_errors=True)
    return {"cameras": cameras_path, "views": views_dir, "sparse": sparse_path, "report": report_path}
