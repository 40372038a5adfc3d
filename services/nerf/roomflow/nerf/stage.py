"""nerf: the dense-cloud stage, backends stereo (CPU) | nerfstudio (GPU) | oracle (synthetic truth)."""

from __future__ import annotations

import json
import logging
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.capture import load_capture
from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import CloudWriter, make_cloud, open_cloud, write_ply, xyz_of
from roomflow.nerf.nerfstudio_backend import NerfstudioParams, crop_box, run_nerfstudio
from roomflow.nerf.oracle_cloud import OracleParams, oracle_chunks
from roomflow.nerf.multiview import MultiviewParams, dense_multiview
from roomflow.nerf.planes import PlaneProjectionParams, project_onto_local_planes
from roomflow.nerf.stereo import StereoParams, dense_stereo, room_box
from roomflow.core.params import StageParams
from roomflow.core.stages import StageContext, stage

log = logging.getLogger("roomflow.nerf")


class NerfParams(StageParams):
    backend: Literal["stereo", "multiview", "nerfstudio", "oracle"] = Field(default="stereo", description=(
        "stereo: SGBM pairs of nearby frames + voxel votes on CPU (fast; stereo.consistency_views > 0 adds a >= 3-view "
        "check, stereo_check); multiview: rectified pairs cut from the 360 "
        "frames (needs input frames) around each baseline to nearby frames of any lane, kept where a forward-backward "
        "check finds >= 3 views agreeing (CPU); nerfstudio: nerfacto on a GPU; oracle: truth depth of a synthetic capture"))
    stereo: StereoParams = Field(default_factory=StereoParams, description="SGBM and pair checks (stereo, multiview)")
    multiview: MultiviewParams = Field(default_factory=MultiviewParams)
    nerfstudio: NerfstudioParams = Field(default_factory=NerfstudioParams)
    oracle: OracleParams = Field(default_factory=OracleParams)
    view_size_px: int | None = Field(default=None, ge=32, le=4096, description=(
        "stereo: re-cut the views at this size from the equirect frames (input frames) with the SfM poses and scaled "
        "intrinsics, so SfM runs on small views and the dense step on large ones; multiview: the size of its "
        "rectified views (unless multiview.size_px); None: sfm's view size"))
    planes: PlaneProjectionParams = Field(default_factory=PlaneProjectionParams, description=(
        "stereo and multiview clouds: points move onto the plane fitted to their 15 cm cell (roomflow.nerf.planes)"))
    export_ply: bool = Field(default=False, description="also write cloud.ply (for people)")
    quality_points: int = Field(default=200_000, ge=1000, description="points sampled for the truth distance")


def load_cameras(path: Path) -> CameraSet:
    try:
        return CameraSet.model_validate_json(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise InputError(f"{path}: not a camera set: {error}", hint="give the `cameras` output of sfm") from None


@stage("nerf", version="10", params=NerfParams,
       inputs={"cameras": "CameraSet JSON (room frame)", "views": "folder of the view JPEGs",
               "sparse": "sparse SfM points (cloud .npy)", "capture": "synthetic capture (oracle, truth report)",
               "frames": "ingest frames folder (equirect; needed by view_size_px and backend multiview)"},
       optional_inputs=("views", "sparse", "capture", "frames"), resources="cpu",
       outputs={"cloud": "dense cloud, roomflow .npy, room frame, m", "report": "JSON quality report",
                "ply": "binary PLY of the cloud (only with export_ply)"})
def nerf(ctx: StageContext, params: NerfParams) -> dict[str, Path]:
    """Dense coloured point cloud of the room (room frame, metres)."""
    cameras = load_cameras(ctx.inputs["cameras"])
    capture_dir = ctx.inputs.get("capture")
    capture = load_capture(capture_dir, required=False)
    report: dict = {"backend": params.backend}
    if params.backend == "oracle":
        if capture is None:
            raise InputError("nerf backend 'oracle' needs the synthetic capture as input `capture`",
                             hint="pass --in capture=<capture folder>, or use backend stereo")
        frames = {v.frame_index for v in cameras.views if v.frame_index is not None} or None
        chunks: Iterator = oracle_chunks(capture, Path(capture_dir), frames, params.oracle)
    else:
        for name in ("views", "sparse"):
            if name not in ctx.inputs:
                raise InputError(f"nerf backend {params.backend!r} needs input `{name}` (from sfm)")
        sparse = xyz_of(open_cloud(ctx.inputs["sparse"])).astype(np.float64)
        if params.backend == "multiview":
            if "frames" not in ctx.inputs:
                raise InputError("nerf backend 'multiview' needs input `frames` (the ingest frames: it cuts its "
                                 "rectified pairs from the 360 frames)",
                                 hint="pass --in frames=<ingest frames folder> (`roomflow run` passes them)")
            chunks, pair_report = dense_multiview(cameras, Path(ctx.inputs["frames"]), sparse, params.stereo,
                                                  params.multiview, size_px=params.view_size_px,
                                                  track=ctx.progress.track)
            report["multiview"] = pair_report
            if pair_report["accepted"] == 0:
                raise InputError(f"no multiview pair passed the sparse-point check ({pair_report})",
                                 hint="the frames may be too close or too far apart; check the sfm report")
        elif params.backend == "stereo":
            views_dir = Path(ctx.inputs["views"])
            dense_cameras = cameras
            if params.view_size_px is not None:
                size_px = _dense_size(ctx, cameras, params.view_size_px)
                dense_cameras, views_dir = _recut(ctx, cameras, size_px)
                report["view_size_px"] = size_px
            chunks, pair_report = dense_stereo(dense_cameras, views_dir, sparse, params.stereo,
                                               track=ctx.progress.track)
            report["stereo"] = pair_report
            if pair_report["accepted"] == 0:
                raise InputError(f"no stereo pair passed the sparse-point check ({pair_report})",
                                 hint="the frames may be too close or too far apart; check the sfm report")
        else:
            points, colors = run_nerfstudio(cameras, Path(ctx.inputs["views"]), ctx.work_dir / "nerfstudio",
                                            params.nerfstudio)
            keep = crop_box(points, *room_box(sparse), params.nerfstudio.crop_margin_m)
            report["nerfstudio"] = {"exported": len(points), "kept_after_crop": int(keep.sum())}
            chunks = iter([(points[keep].astype(np.float32), colors[keep])])
    if params.backend in ("stereo", "multiview") and params.planes.enabled:
        chunks, report["plane_projection"] = _projected(chunks, params.planes)
    path = ctx.output_path("cloud.npy")
    with CloudWriter(path) as writer:
        for xyz, rgb in chunks:
            writer.append(make_cloud(xyz, rgb))
        count = writer.count
    if count == 0:
        path.unlink(missing_ok=True)
        raise InputError(f"nerf backend {params.backend!r} produced no points")
    report["points"] = count
    cloud = open_cloud(path)
    if capture is not None:
        report["truth"] = truth_report(cloud, cameras, capture, Path(capture_dir), params.quality_points)
    outputs = {"cloud": path}
    if params.export_ply:
        outputs["ply"] = write_ply(ctx.output_path("cloud.ply"), cloud)
    report_path = ctx.output_path("report.json")
    report_path.write_text(json.dumps(report, indent=1))
    outputs["report"] = report_path
    ctx.figures.update(points=count, **{f"truth_{k}": v for k, v in report.get("truth", {}).get("fitted", {}).items()})
    return outputs


def _projected(chunks: Iterator, params: PlaneProjectionParams) -> tuple[Iterator, dict]:
    """The fused cloud in one chunk, its points moved onto their local planes; and what moved."""
    parts = list(chunks)
    if not parts:
        return iter(()), {"moved_share": 0.0}
    xyz = np.concatenate([part[0] for part in parts])
    rgb = np.concatenate([part[1] for part in parts])
    projected, moved = project_onto_local_planes(xyz, params)
    return iter([(projected, rgb)]), {"moved_share": moved, "cell_m": params.cell_m}


def _dense_size(ctx: StageContext, cameras: CameraSet, asked_px: int) -> int:
    """``asked_px``, but no larger than the frames' own resolution allows (roomflow.nerf.recut.native_size_px)
    and no smaller than SfM's views: a 1536 px equirect holds a 100 deg view of about 580 px."""
    from roomflow.core.contracts.frames import load_frames_manifest
    from roomflow.nerf.recut import native_size_px

    if "frames" not in ctx.inputs:
        return asked_px  # _recut says what is missing
    width = load_frames_manifest(Path(ctx.inputs["frames"])).width
    size_px = max(min(asked_px, native_size_px(cameras, width)), cameras.views[0].width)
    if size_px < asked_px:
        log.warning("nerf: dense views at %d px, not the %d asked: the %d px frames hold no more detail",
                    size_px, asked_px, width)
    return size_px


def _recut(ctx: StageContext, cameras: CameraSet, size_px: int) -> tuple[CameraSet, Path]:
    """The views re-cut at ``size_px`` from input ``frames`` (roomflow.nerf.recut) and their folder."""
    from roomflow.nerf.recut import recut_views

    if "frames" not in ctx.inputs:
        raise InputError(f"nerf view_size_px={size_px} needs input `frames` (the ingest frames)",
                         hint="pass --in frames=<ingest frames folder>, or leave view_size_px unset")
    views_dir = ctx.work_dir / "dense_views"
    return recut_views(cameras, Path(ctx.inputs["frames"]), size_px, views_dir, track=ctx.progress.track), views_dir


def truth_report(cloud: np.ndarray, cameras: CameraSet, capture, capture_dir: Path, sample: int) -> dict:
    """Distance from the cloud to the truth surface: in the room frame as is ('raw'), and after the
    camera-centre similarity fit ('fitted', isolating the dense step from the SfM error)."""
    from roomflow.nerf.truth_distance import distance_figures, truth_scene
    from roomflow.core.geometry.camera_truth import fit_to_truth
    from roomflow.core.geometry.similarity import transform_points

    scene = truth_scene(capture, capture_dir)
    if scene is None:
        return {}
    rng = np.random.default_rng(0)
    chosen = np.sort(rng.choice(len(cloud), size=min(sample, len(cloud)), replace=False))
    points = xyz_of(cloud[chosen]).astype(np.float64)
    result = {"raw": distance_figures(scene, points)}
    fit = fit_to_truth(cameras, capture)
    fitted = transform_points(points, np.asarray(fit["truth_from_estimate"])) if fit is not None else points
    result["fitted"] = distance_figures(scene, fitted) if fit is not None else result["raw"]
    if capture.truth_scene and (Path(capture_dir) / capture.truth_scene).is_file():
        from roomflow.core.contracts.scene import Scene
        from roomflow.nerf.truth_distance import horizontal_surfaces, points_below_floor, points_near

        truth = Scene.model_validate_json((Path(capture_dir) / capture.truth_scene).read_text())
        surfaces = horizontal_surfaces(truth)
        if surfaces is not None:  # seats and table tops: estimated over the whole cloud from the sample
            result["seat_top_points_2cm"] = int(points_near(surfaces, fitted) * len(cloud) / len(points))
        result["below_floor_share"] = points_below_floor(truth, fitted) / len(points)  # > 5 cm under floor / tiers
    return result
