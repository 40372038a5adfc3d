"""The `multiview` dense backend (CPU): every view a reference, depth checked across at least three views.

Per reference view, up to ``neighbours`` other views (any frame: across lanes of the walk too) are
chosen by a usable baseline, optical axes within ``max_axis_angle_deg``, a sideways baseline (the
rectification of roomflow.nerf.stereo) and the sparse SfM points both see, best first. Each
(reference, neighbour) pair is rectified and matched by SGBM and judged against the sparse points
(roomflow.nerf.stereo.pair_depth); its depth is re-projected into the reference camera (a z-buffer).
A reference pixel is kept when at least ``min_agreeing`` pair depths agree within
``agree_tolerance`` (relative) of their median -- the pixel is then seen consistently by at least
min_agreeing + 1 views -- with confidence = agreeing pairs / judged pairs. Oblique horizontal
surfaces (seats, table tops) survive because they are matched in whichever neighbours see them,
not only in the next frame along the walk. Kept points are fused by voxel (roomflow.nerf.fusion).
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import cv2
import numpy as np
from pydantic import Field

from roomflow.core.contracts.cameras import CameraSet, CameraView
from roomflow.core.params import StageParams
from roomflow.nerf.stereo import StereoParams, backproject, pair_depth

log = logging.getLogger("roomflow.nerf.multiview")


class MultiviewParams(StageParams):
    neighbours: int = Field(default=4, ge=2, description="neighbour views per reference view")
    max_axis_angle_deg: float = Field(default=50.0, gt=0, le=90, description="largest angle between optical axes")
    min_shared_points: int = Field(default=20, ge=1, description="sparse points a neighbour must share with the reference")
    agree_tolerance: float = Field(default=0.01, gt=0, description="relative depth agreement of two pair depths")
    min_agreeing: int = Field(default=2, ge=1, description=(
        "pair depths that must agree at a pixel (the pixel is then seen by this many + 1 views)"))
    min_confidence: float = Field(default=0.0, ge=0, le=1, description="drop pixels below this confidence")
    min_references: int = Field(default=1, ge=1, description=(
        "fusion: reference views whose consistent depth must fall in a voxel to keep it"))


def _visible(points: np.ndarray, view: CameraView) -> np.ndarray:
    """Boolean per sparse point: in front of the view and inside its image."""
    camera = points @ view.R.T + view.t
    front = camera[:, 2] > 0.05
    uv = camera @ view.K.T
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = uv[:, 0] / uv[:, 2], uv[:, 1] / uv[:, 2]
    return front & (u >= 0) & (v >= 0) & (u < view.width) & (v < view.height)


def choose_neighbours(cameras: CameraSet, sparse: np.ndarray, stereo: StereoParams,
                      params: MultiviewParams) -> dict[str, list[CameraView]]:
    """Reference view name -> its neighbour views, most shared sparse points first."""
    views = list(cameras.views)
    sample = sparse[np.random.default_rng(0).choice(len(sparse), min(len(sparse), 20_000), replace=False)] \
        if len(sparse) else sparse
    seen = np.stack([_visible(sample, v) for v in views]) if len(sample) else np.zeros((len(views), 0), bool)
    centres = np.stack([v.centre for v in views])
    axes = np.stack([v.R[2] for v in views])
    max_cosine_side = np.cos(np.deg2rad(stereo.min_side_angle_deg))
    min_axis_cosine = np.cos(np.deg2rad(params.max_axis_angle_deg))
    chosen: dict[str, list[CameraView]] = {}
    for index, view in enumerate(views):
        baseline = centres - centres[index]
        length = np.linalg.norm(baseline, axis=1)
        mean_axis = axes + axes[index]
        with np.errstate(divide="ignore", invalid="ignore"):
            side = np.abs(np.sum(baseline * mean_axis, axis=1)) / length / np.linalg.norm(mean_axis, axis=1)
        shared = (seen & seen[index]).sum(axis=1)
        ok = ((length >= stereo.min_baseline_m) & (length <= stereo.max_baseline_m) & (side <= max_cosine_side)
              & (axes @ axes[index] >= min_axis_cosine) & (shared >= params.min_shared_points))
        ok[index] = False
        order = np.flatnonzero(ok)[np.argsort(-shared[ok], kind="stable")][:params.neighbours]
        chosen[view.name] = [views[k] for k in order]
    return chosen


def _zbuffer(world: np.ndarray, view: CameraView) -> np.ndarray:
    """Depth map (m, 0 = none) of world points seen by ``view``: the nearest per pixel."""
    camera = world @ view.R.T + view.t
    z = camera[:, 2]
    front = z > 1e-3
    uv = camera[front] @ view.K.T
    u = np.floor(uv[:, 0] / uv[:, 2]).astype(np.int64)
    v = np.floor(uv[:, 1] / uv[:, 2]).astype(np.int64)
    z = z[front]
    inside = (u >= 0) & (v >= 0) & (u < view.width) & (v < view.height)
    flat = v[inside] * view.width + u[inside]
    depth = np.full(view.width * view.height, np.inf, np.float32)
    np.minimum.at(depth, flat, z[inside].astype(np.float32))
    depth[~np.isfinite(depth)] = 0
    return depth.reshape(view.height, view.width)


def consistent_depth(maps: list[np.ndarray], tolerance: float, min_agreeing: int) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel of the reference: the mean of the pair depths within ``tolerance`` of their median
    (0 where fewer than ``min_agreeing`` agree) and the confidence (agreeing / pairs with a depth)."""
    stack = np.stack(maps)  # (k, H, W), 0 = no depth
    valid = stack > 0
    count = valid.sum(axis=0)
    masked = np.where(valid, stack, np.nan)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # pixels no pair saw: all-NaN medians
        median = np.nanmedian(masked, axis=0)
        agree = valid & (np.abs(stack - median) <= tolerance * median)
    agreeing = agree.sum(axis=0)
    depth = np.where(agreeing >= min_agreeing, np.where(agree, stack, 0).sum(axis=0) / np.maximum(agreeing, 1), 0)
    confidence = np.where(count > 0, agreeing / np.maximum(count, 1), 0.0)
    return depth.astype(np.float32), confidence.astype(np.float32)


def reference_points(view: CameraView, depth: np.ndarray, image: np.ndarray, stride: int):
    """World points (N,3) and RGB of the reference pixels with a depth (every stride-th)."""
    rows, cols = np.nonzero(depth[::stride, ::stride] > 0)
    rows, cols = rows * stride, cols * stride
    z = depth[rows, cols].astype(np.float64)
    K = view.K
    camera = np.stack([((cols + 0.5) - K[0, 2]) / K[0, 0] * z, ((rows + 0.5) - K[1, 2]) / K[1, 1] * z, z], axis=1)
    world = (camera - view.t) @ view.R
    return world, cv2.cvtColor(image, cv2.COLOR_BGR2RGB)[rows, cols]


def dense_multiview(cameras: CameraSet, views_dir: Path, sparse: np.ndarray, stereo: StereoParams,
                    params: MultiviewParams, track: Callable = lambda items, **_: items
                    ) -> tuple[Iterator[tuple[np.ndarray, np.ndarray]], dict]:
    """Fused multi-view-consistent points (chunks of (xyz, rgb), room frame) and a report."""
    from roomflow.nerf.fusion import VoxelVotes

    neighbours = choose_neighbours(cameras, sparse, stereo, params)
    votes = VoxelVotes(stereo.voxel_m)
    pairs = accepted = rejected = references = 0
    kept_pixels, confidences = 0, []
    for view in track(cameras.views, desc="reference views"):
        maps = []
        for other in neighbours[view.name]:
            pairs += 1
            result = pair_depth(view, other, Path(views_dir), sparse, stereo)
            if result is None or result.agree_share < stereo.min_agree_share:
                rejected += 1
                continue
            accepted += 1
            maps.append(_zbuffer(backproject(result, 1)[0], view))
        if len(maps) < params.min_agreeing:
            continue
        depth, confidence = consistent_depth(maps, params.agree_tolerance, params.min_agreeing)
        depth[confidence < params.min_confidence] = 0
        image = cv2.imread(str(Path(views_dir) / view.image), cv2.IMREAD_COLOR)
        if image is None:
            continue
        references += 1
        kept = depth > 0
        kept_pixels += int(kept.sum())
        confidences.append(float(confidence[kept].mean()) if kept.any() else 0.0)
        votes.add_map(*reference_points(view, depth, image, stereo.pixel_stride))
    xyz, rgb, maps_per_point = votes.result(params.min_references)
    report = {"references": references, "pairs": pairs, "accepted": accepted, "rejected": rejected,
              "kept_pixels": kept_pixels, "mean_confidence": float(np.mean(confidences)) if confidences else 0.0,
              "points": len(xyz), "mean_maps_per_point": float(maps_per_point.mean()) if len(xyz) else 0.0}

    def chunks(size: int = 2_000_000) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        for start in range(0, len(xyz), size):
            yield xyz[start:start + size], rgb[start:start + size]

    return chunks(), report
