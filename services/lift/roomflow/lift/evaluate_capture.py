"""Measure segment (oracle) -> lift -> instance on a synthetic capture against its truth.

Cameras are the capture's TRUE rig views (the sfm oracle's), the cloud is the truth-depth cloud
with noise and floaters (the nerf stage's oracle backend), masks come from the segment stage's
oracle backend with its default corruption. Every stage runs through roomflow.core.local_run
(this module imports no other stage). Prints / returns per category point precision and recall of
the lifted points and the true instances covered by components (roomflow.lift.evaluation);
timings are each stage run's wall time, storing its inputs and outputs included.

    .venv/bin/python -m roomflow.lift.evaluate_capture CAPTURE_DIR WORK_DIR [--size 480] [--stride 4]
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path
from typing import Any

import numpy as np

from roomflow.core.contracts.capture import load_capture
from roomflow.core.formats.cloud import open_cloud, xyz_of
from roomflow.core.geometry.rig import RigParams, truth_camera_set
from roomflow.core.local_run import run_stage_locally
from roomflow.lift.evaluation import PointTruth, covered_instances, precision_recall

log = logging.getLogger("roomflow.lift.evaluate")


def oracle_inputs(capture_dir: Path, work: Path, size_px: int, stride: int, floater_share: float,
                  noise_m: float, seed: int = 0) -> tuple[Path, Path, PointTruth]:
    """cameras.json (true rig views), the nerf oracle's cloud (truth depth + noise + floaters) and each point's truth.

    The truth is the provenance of each point: the instance / category of the equirect pixel it was
    back-projected from (the oracle writes one point per valid depth pixel at the stride, frame by
    frame); points the oracle moved into free space (floaters: distance off the rendered depth by
    more than 5 cm + 5 sigma of the noise) get instance -1."""
    manifest = load_capture(capture_dir)
    poses = [(f.index, np.asarray(f.world_from_pano), np.asarray(f.centre)) for f in manifest.frames]
    cameras = truth_camera_set(poses, RigParams(size_px=size_px))
    cameras_path = work / "cameras.json"
    cameras_path.write_text(cameras.model_dump_json())
    oracle = {"pixel_stride": stride, "noise_m": noise_m, "floater_share": floater_share, "seed": seed}
    cloud_path = run_stage_locally("nerf", {"cameras": cameras_path, "capture": capture_dir},
                                   {"backend": "oracle", "oracle": oracle, "quality_points": 1000},
                                   work / "nerf").outputs["cloud"]
    xyz = xyz_of(open_cloud(cloud_path))
    records = [f for f in manifest.frames if f.depth and f.centre is not None]  # the oracle's frames
    instances, categories, start = [], [], 0
    for record in records:
        depth = np.load(capture_dir / record.depth)[::stride, ::stride]
        with np.load(capture_dir / record.labels) as archive:
            instance_map = archive["instance"][::stride, ::stride]
            category_map = archive["category"][::stride, ::stride]
        valid = depth > 0
        chunk = xyz[start:start + int(valid.sum())]
        start += len(chunk)
        moved = np.abs(np.linalg.norm(chunk - np.asarray(record.centre), axis=1) - depth[valid]) > 0.05 + 5 * noise_m
        instances.append(np.where(moved, -1, instance_map[valid]).astype(np.int32))
        categories.append(np.where(moved, -1, category_map[valid].astype(np.int16)))
    if start != len(xyz):
        raise RuntimeError(f"the oracle cloud has {len(xyz)} points, the capture's depth maps {start}")
    truth = PointTruth(np.concatenate(instances), np.concatenate(categories), list(manifest.categories))
    return cameras_path, cloud_path, truth


def evaluate(capture_dir: Path, work: Path, size_px: int = 480, stride: int = 4, floater_share: float = 0.05,
             noise_m: float = 0.003, segment_params: dict[str, Any] | None = None,
             lift_params: dict[str, Any] | None = None, instance_params: dict[str, Any] | None = None,
             categories: tuple[str, ...] = ("chair", "table")) -> dict:
    """The figures of the chain on ``capture_dir``; stage params as mappings (their stages' params models)."""
    work.mkdir(parents=True, exist_ok=True)
    timings = {}
    started = time.perf_counter()
    cameras, cloud, truth = oracle_inputs(capture_dir, work, size_px, stride, floater_share, noise_m)
    timings["inputs_s"] = time.perf_counter() - started
    started = time.perf_counter()
    masks = run_stage_locally("segment", {"cameras": cameras, "capture": capture_dir},
                              segment_params or {"backend": "oracle"}, work / "segment").outputs["masks"]
    timings["segment_s"] = time.perf_counter() - started
    started = time.perf_counter()
    lifted = run_stage_locally("lift", {"cloud": cloud, "cameras": cameras, "masks": masks}, lift_params,
                               work / "lift")
    timings["lift_s"] = time.perf_counter() - started
    started = time.perf_counter()
    instances = run_stage_locally("instance", {"lifted": lifted.outputs["lifted"]},
                                  instance_params or {"categories": list(categories)},
                                  work / "instance").outputs["instances"]
    timings["instance_s"] = time.perf_counter() - started
    views = json.loads(cameras.read_text())["views"]
    report = {"points": int(len(truth.instance)), "point_views": int(lifted.figures.get("point_views", 0)),
              "views": len(views), "floaters": int((truth.instance < 0).sum()),
              "timings": {k: round(v, 1) for k, v in timings.items()}, "categories": {}}
    for category in categories:
        index = np.load(lifted.outputs["lifted"] / f"{category}.npz")["index"]
        precision, recall = precision_recall(index, truth.is_category(category))
        labels = np.load(instances / f"{category}.npz")["labels"]
        truth_ids = set(np.unique(truth.instance[truth.is_category(category)]).tolist()) - {0, -1}
        covered = covered_instances(labels, truth.instance[index])
        report["categories"][category] = {
            "precision": round(precision, 4), "recall": round(recall, 4), "lifted": int(len(index)),
            "true_points": int(truth.is_category(category).sum()), "components": int(labels.max() + 1) if len(labels) else 0,
            "true_instances": len(truth_ids), "covered": len(covered & truth_ids)}
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("capture", type=Path)
    parser.add_argument("work", type=Path)
    parser.add_argument("--size", type=int, default=480, help="pinhole view size, px")
    parser.add_argument("--stride", type=int, default=4, help="equirect pixel stride of the oracle cloud")
    parser.add_argument("--floaters", type=float, default=0.05)
    parser.add_argument("--noise", type=float, default=0.003)
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    report = evaluate(args.capture, args.work, args.size, args.stride, args.floaters, args.noise)
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
