"""Benchmarks of lift and instance, with their baselines measured in the same run.

1. Lift throughput (point-views per second) on a synthetic room cloud (points on the walls, floor,
   ceiling and box chairs/tables of roomflow.testing.boxscene, uniformly sampled) x V views of
   1200 px (8 per frame on a loop), masks = random rectangles (~10% of each view). Baseline: a
   plain numpy projection of all points into one view (project, bounds, mask lookup, vote), the
   "~16 M points/s per view" trial; figures: the whole algorithm's points per second per view
   and in total (culling), and their ratios to the baseline.
2. Instance extraction on N points of well separated box chairs: roomflow.instance voxel
   components vs Open3D cluster_dbscan(eps = voxel diagonal, min_points = 1), with the adjusted
   Rand index of the two labelings.

    .venv/bin/python -m roomflow.lift.bench_lift [--quick]
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.formats.masks import MaskIndex, ViewMasks, write_index, write_view_masks
from roomflow.testing.boxscene import BoxScene, camera_set, chair, classroom_scene, frame_centres
from roomflow.testing.stages import stage_context


def room_cloud(points: int, seed: int = 0) -> np.ndarray:
    scene = classroom_scene()
    rng = np.random.default_rng(seed)
    probe, _ = scene.sample_surfaces(0.02, rng, room_spacing_m=0.02)
    spacing = 0.02 * np.sqrt(len(probe) / points)
    xyz, _ = scene.sample_surfaces(spacing, rng, room_spacing_m=spacing)
    return xyz[rng.permutation(len(xyz))[:points]].astype(np.float32)


def random_masks(cameras, directory: Path, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    views = {}
    for view in cameras.views:
        labels = np.zeros((view.height, view.width), np.uint16)
        for number in range(1, 5):
            w, h = rng.integers(view.width // 10, view.width // 5, 2)
            x, y = rng.integers(0, view.width - w), rng.integers(0, view.height - h)
            labels[y:y + h, x:x + w] = number
        write_view_masks(directory, view.name, {"chair": labels})
        views[view.name] = ViewMasks(width=view.width, height=view.height, scores={"chair": [0.9] * 4})
    write_index(directory, MaskIndex(categories=["chair"], backend="oracle", views=views))


def plain_projection_rate(xyz: np.ndarray, cameras, directory: Path, views: int = 3) -> float:
    """Points per second per view of a plain numpy projection: every point, P = K R on (3, N)
    coordinates, bounds, mask lookup, vote (no ordering, culling or depth band)."""
    from roomflow.core.formats.masks import read_view_labels

    xyz_t = np.ascontiguousarray(xyz.T)
    votes = np.zeros(len(xyz), np.uint16)
    started = time.perf_counter()
    for view in cameras.views[:views]:
        inside_mask = np.r_[(read_view_labels(directory, view.name, "chair") > 0).ravel(), False]
        homogeneous = (view.K @ view.R).astype(np.float32) @ xyz_t + (view.K @ view.t).astype(np.float32)[:, None]
        z = homogeneous[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u, v = homogeneous[0] / z, homogeneous[1] / z
            ok = (z > 1e-3) & (u >= 0) & (u < view.width) & (v >= 0) & (v < view.height)
            flat = np.where(ok, v.astype(np.int32) * view.width + u.astype(np.int32), -1)
        votes += inside_mask[flat]
    return len(xyz) * views / (time.perf_counter() - started)


def bench_lift(points: int, frames: int, work: Path) -> dict[str, float]:
    from roomflow.lift.stage import CategoryLiftParams, LiftParams, lift

    xyz = room_cloud(points)
    cameras = camera_set(frame_centres(classroom_scene(), frames), size_px=1200)
    (work / "cameras.json").write_text(cameras.model_dump_json())
    save_cloud(work / "cloud.npy", make_cloud(xyz))
    random_masks(cameras, work / "masks")
    baseline = plain_projection_rate(xyz, cameras, work / "masks")
    params = LiftParams(rules={"chair": CategoryLiftParams(patch_px=32, sigma=0.75, tau_mv=2)}, required=[])
    ctx = stage_context("lift", {"cloud": work / "cloud.npy", "cameras": work / "cameras.json",
                                 "masks": work / "masks"}, work / "lift")
    started = time.perf_counter()
    lift(ctx, params)
    wall = time.perf_counter() - started
    views = len(cameras.views)
    figures = {"points": points, "views": views, "wall_s": wall, "baseline_points_per_s_per_view": baseline,
               "nominal_point_views_per_s": points * views / wall,
               "projected_point_views_per_s": ctx.figures["point_views"] / wall,
               "projected_share": ctx.figures["point_views"] / (points * views),
               "lifted_points": ctx.figures["lifted_chair"]}
    figures["projected_ratio"] = figures["projected_point_views_per_s"] / baseline
    figures["nominal_ratio"] = figures["nominal_point_views_per_s"] / baseline
    return figures


def adjusted_rand(a: np.ndarray, b: np.ndarray) -> float:
    """Adjusted Rand index of two labelings (Hubert & Arabie) from their contingency table."""
    from scipy.sparse import coo_matrix

    _, a = np.unique(a, return_inverse=True)
    _, b = np.unique(b, return_inverse=True)
    table = coo_matrix((np.ones(len(a)), (a.ravel(), b.ravel()))).tocsr()
    pairs = lambda x: (x * (x - 1) / 2).sum()  # noqa: E731
    index = pairs(table.data)
    rows, cols = pairs(np.asarray(table.sum(axis=1)).ravel()), pairs(np.asarray(table.sum(axis=0)).ravel())
    expected = rows * cols / pairs(np.array([len(a)], float))
    return float((index - expected) / (0.5 * (rows + cols) - expected))


def bench_instance(points: int) -> dict[str, float]:
    import open3d as o3d

    from roomflow.core.geometry.components import median_spacing, voxel_components

    per_chair = 50_000
    count = max(1, points // per_chair)
    side = int(np.ceil(np.sqrt(count)))
    scene = BoxScene(room=(side * 1.0 + 1, side * 1.0 + 1, 3.0),
                     objects=[chair(0.7 + (k % side) * 1.0, 0.7 + (k // side) * 1.0) for k in range(count)])
    rng = np.random.default_rng(0)
    probe, _ = scene.sample_surfaces(0.01, rng, room=False)
    xyz, _ = scene.sample_surfaces(0.01 * np.sqrt(len(probe) / points), rng, room=False)
    voxel = 2.5 * median_spacing(xyz)
    started = time.perf_counter()
    ours = voxel_components(xyz, voxel)
    ours_s = time.perf_counter() - started
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz.astype(np.float64)))
    started = time.perf_counter()
    theirs = np.asarray(cloud.cluster_dbscan(eps=voxel * np.sqrt(3), min_points=1))
    open3d_s = time.perf_counter() - started
    return {"points": len(xyz), "chairs": count, "voxel_m": voxel, "ours_s": ours_s, "open3d_dbscan_s": open3d_s,
            "speedup": open3d_s / ours_s, "components_ours": int(ours.max() + 1),
            "components_open3d": int(theirs.max() + 1), "adjusted_rand": adjusted_rand(ours, theirs)}


def main(quick: bool = False) -> None:
    lift_points, frames, instance_points = (1_000_000, 6, 1_000_000) if quick else (10_000_000, 25, 10_000_000)
    with tempfile.TemporaryDirectory() as folder:
        figures = bench_lift(lift_points, frames, Path(folder))
    print(f"lift: {figures['points']:,} points x {figures['views']} views (1200 px), whole stage (ordering, votes, "
          f"depth band, outputs) in {figures['wall_s']:.1f} s; plain numpy projection "
          f"{figures['baseline_points_per_s_per_view'] / 1e6:.1f} M points/s per view")
    print(f"  projected (after culling, both passes) {figures['projected_point_views_per_s'] / 1e6:.1f} M point-views/s "
          f"= {figures['projected_ratio']:.2f} x plain; culling kept {figures['projected_share']:.1%} of the pairs")
    print(f"  in total {figures['nominal_point_views_per_s'] / 1e6:.1f} M point-views/s (N x V / wall) "
          f"= {figures['nominal_ratio']:.2f} x plain")
    result = bench_instance(instance_points)
    print(f"instance: {result['points']:,} points ({result['chairs']} chairs), voxel {result['voxel_m'] * 1000:.1f} mm: "
          f"voxel components {result['ours_s']:.2f} s, Open3D cluster_dbscan(eps = voxel diagonal) "
          f"{result['open3d_dbscan_s']:.2f} s, speedup {result['speedup']:.1f}x; components "
          f"{result['components_ours']} vs {result['components_open3d']}, adjusted Rand {result['adjusted_rand']:.4f}")


if __name__ == "__main__":
    from roomflow.core.bench import bench_parser

    main(quick=bench_parser(__spec__.name, __doc__).parse_args().quick)
