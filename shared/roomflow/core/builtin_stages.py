"""Small real stages in the core package: used by the starter demo and the bus tests.

- ``samplecloud``: points sampled on the surfaces of a box room (a deterministic test cloud)
- ``voxeldown``: voxel-grid downsampling of a cloud (mean position and colour per voxel)
- ``cloudstats``: point count, bounding box and spacing of a cloud as JSON
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from pydantic import Field

from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import make_cloud, open_cloud, rgb_of, save_cloud, xyz_of
from roomflow.core.params import StageParams
from roomflow.core.stages import StageContext, stage


class SampleCloudParams(StageParams):
    room_size: tuple[float, float, float] = Field(default=(5.71, 7.22, 2.90), description="Lx, Ly, H in metres")
    points: int = Field(default=200_000, gt=0, le=200_000_000)
    noise_m: float = Field(default=0.005, ge=0, description="Gaussian noise, metres")
    seed: int = 0


@stage("samplecloud", version="1", params=SampleCloudParams, inputs={}, outputs={"cloud": "box-room cloud"})
def sample_cloud(ctx: StageContext, params: SampleCloudParams) -> dict[str, Path]:
    """Sample a coloured point cloud on the six faces of a box room (room frame, metres)."""
    rng = np.random.default_rng(params.seed)
    lx, ly, h = params.room_size
    areas = np.array([lx * ly, lx * ly, lx * h, lx * h, ly * h, ly * h])
    face = rng.choice(6, size=params.points, p=areas / areas.sum())
    a, b = rng.random(params.points), rng.random(params.points)
    xyz = np.empty((params.points, 3))
    for index, (ax, bx, fixed_axis, fixed_value) in enumerate(
            [(0, 1, 2, 0.0), (0, 1, 2, h), (0, 2, 1, 0.0), (0, 2, 1, ly), (1, 2, 0, 0.0), (1, 2, 0, lx)]):
        chosen = face == index
        extents = (lx, ly, h)
        xyz[chosen, ax] = a[chosen] * extents[ax]
        xyz[chosen, bx] = b[chosen] * extents[bx]
        xyz[chosen, fixed_axis] = fixed_value
    xyz += rng.normal(scale=params.noise_m, size=xyz.shape) if params.noise_m else 0.0
    rgb = (np.stack([face * 40 % 256, 128 + face * 20, 255 - face * 30], axis=1)).astype(np.uint8)
    path = ctx.output_path("cloud.npy")
    save_cloud(path, make_cloud(xyz.astype(np.float32), rgb))
    ctx.figures["points"] = params.points
    return {"cloud": path}


class VoxelDownParams(StageParams):
    voxel_m: float = Field(default=0.02, gt=0, description="voxel edge, metres")
    passes: int = Field(default=1, ge=1, le=100, description="repeat the reduction (load tests)")


@stage("voxeldown", version="1", params=VoxelDownParams, inputs={"cloud": "a cloud"},
       outputs={"cloud": "downsampled cloud"})
def voxel_down(ctx: StageContext, params: VoxelDownParams) -> dict[str, Path]:
    """Voxel-grid downsample: one point per occupied voxel at the mean position and colour."""
    cloud = open_cloud(ctx.inputs["cloud"])
    if len(cloud) == 0:
        raise InputError("voxeldown: the input cloud is empty", hint="check the stage that produced it")
    xyz, rgb = xyz_of(cloud).astype(np.float64), rgb_of(cloud).astype(np.float64)
    for index in ctx.progress.track(range(params.passes), desc="passes"):
        keys = np.floor(xyz / params.voxel_m).astype(np.int64)
        _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        inverse = inverse.ravel()
        sums = np.zeros((len(counts), 3))
        np.add.at(sums, inverse, xyz)
        colour = np.zeros((len(counts), 3))
        np.add.at(colour, inverse, rgb)
        reduced_xyz, reduced_rgb = sums / counts[:, None], colour / counts[:, None]
    path = ctx.output_path("cloud.npy")
    save_cloud(path, make_cloud(reduced_xyz.astype(np.float32), reduced_rgb.round().astype(np.uint8)))
    ctx.figures.update(points_in=int(len(cloud)), points_out=int(len(reduced_xyz)))
    return {"cloud": path}


class CloudStatsParams(StageParams):
    sample_points: int = Field(default=20_000, gt=0, description="points used to estimate spacing")


@stage("cloudstats", version="1", params=CloudStatsParams, inputs={"cloud": "a cloud"},
       outputs={"stats": "JSON: count, bbox (m), median nearest-neighbour spacing (m)"})
def cloud_stats(ctx: StageContext, params: CloudStatsParams) -> dict[str, Path]:
    """Point count, bounding box and median nearest-neighbour spacing of a cloud."""
    from scipy.spatial import cKDTree

    cloud = open_cloud(ctx.inputs["cloud"])
    if len(cloud) < 2:
        raise InputError("cloudstats: the cloud has fewer than 2 points")
    xyz = xyz_of(cloud)
    tree = cKDTree(xyz)
    rng = np.random.default_rng(0)
    sample = xyz[rng.choice(len(xyz), size=min(params.sample_points, len(xyz)), replace=False)]
    distances, _ = tree.query(sample, k=2)
    stats = {"points": int(len(xyz)), "bbox_min": xyz.min(axis=0).tolist(), "bbox_max": xyz.max(axis=0).tolist(),
             "median_spacing_m": float(np.median(distances[:, 1]))}
    path = ctx.output_path("stats.json")
    path.write_text(json.dumps(stats, indent=1))
    ctx.figures.update(stats)
    return {"stats": path}
