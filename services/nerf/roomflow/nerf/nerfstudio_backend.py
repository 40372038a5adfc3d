"""The `nerfstudio` dense backend (GPU): nerfacto training + point-cloud export, as subprocesses.

nerfstudio pins old opencv/protobuf, so it lives in its own image (docker/nerfstudio/Dockerfile)
and is called through ``ns-train`` / ``ns-export`` on PATH. Frames: our cameras are OpenCV
world-to-camera; nerfstudio's transforms.json holds OpenGL camera-to-world matrices (x right,
y up, z back), so c2w_gl = c2w_cv @ diag(1, -1, -1, 1). ns-export writes points in the dataparser
frame p_ns = scale * (T @ [p; 1]) (dataparser_transforms.json); :func:`read_export` inverts it.
"""

from __future__ import annotations

import json
import logging
import shutil
import subprocess
from pathlib import Path

import numpy as np
from pydantic import Field

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.errors import BackendUnavailable, InputError
from roomflow.core.params import StageParams

log = logging.getLogger("roomflow.nerf.nerfstudio")
OPENCV_TO_OPENGL = np.diag([1.0, -1.0, -1.0, 1.0])


class NerfstudioParams(StageParams):
    method: str = Field(default="nerfacto", description="ns-train method (METHOD: nerfacto, default config)")
    max_iterations: int = Field(default=30000, ge=100, description="training steps (METHOD: 30k)")
    num_points: int = Field(default=10_000_000, ge=1000, description="points ns-export samples")
    crop_margin_m: float = Field(default=0.1, ge=0, description="keep points within the room box + margin, m")
    timeout_s: float = Field(default=4 * 3600, gt=0, description="limit for each subprocess, s")


def write_transforms(cameras: CameraSet, image_prefix: str, path: Path) -> dict:
    """nerfstudio transforms.json (per-frame intrinsics, OpenGL c2w) for a camera set."""
    frames = []
    for view in cameras.views:
        c2w = np.eye(4)
        c2w[:3, :3] = view.R.T
        c2w[:3, 3] = view.centre
        frames.append({"file_path": f"{image_prefix}{view.image}", "fl_x": view.fx, "fl_y": view.fy,
                       "cx": view.cx, "cy": view.cy, "w": view.width, "h": view.height,
                       "transform_matrix": (c2w @ OPENCV_TO_OPENGL).tolist()})
    document = {"camera_model": "OPENCV", "frames": frames}
    path.write_text(json.dumps(document, indent=1))
    return document


def read_export(ply_path: Path, dataparser_path: Path | None) -> tuple[np.ndarray, np.ndarray]:
    """Points (world frame of transforms.json) and colours of an ns-export PLY."""
    import open3d as o3d

    cloud = o3d.io.read_point_cloud(str(ply_path))
    points = np.asarray(cloud.points, dtype=np.float64)
    if len(points) == 0:
        raise InputError(f"{ply_path}: no points in the nerfstudio export")
    colors = (np.asarray(cloud.colors) * 255).round().astype(np.uint8) if cloud.has_colors() \
        else np.full((len(points), 3), 128, np.uint8)
    if dataparser_path is not None:
        transform = json.loads(Path(dataparser_path).read_text())
        matrix = np.asarray(transform["transform"], dtype=np.float64)  # 3x4
        scale = float(transform["scale"])
        points = (points / scale - matrix[:3, 3]) @ matrix[:3, :3]  # R^T (p/s - t) for rows
    return points, colors


def crop_box(points: np.ndarray, low: np.ndarray, high: np.ndarray, margin: float) -> np.ndarray:
    """Boolean mask of the points inside [low - margin, high + margin]."""
    return np.all((points >= low - margin) & (points <= high + margin), axis=1)


def run_nerfstudio(cameras: CameraSet, views_dir: Path, work: Path, params: NerfstudioParams):
    """Train and export; returns (points, colours) in the cameras' frame (uncropped)."""
    if shutil.which("ns-train") is None or shutil.which("ns-export") is None:
        raise BackendUnavailable("the nerfstudio backend needs ns-train and ns-export on PATH",
                                 hint="run in the nerfstudio image (docker/nerfstudio), or pass --backend nerf=stereo "
                                      "(CPU) or nerf=oracle (synthetic)")
    data = work / "data"
    (data / "images").mkdir(parents=True, exist_ok=True)
    for view in cameras.views:
        target = data / "images" / view.image
        if not target.exists():
            shutil.copyfile(Path(views_dir) / view.image, target)
    write_transforms(cameras, "images/", data / "transforms.json")
    outputs = work / "outputs"
    train = ["ns-train", params.method, "--data", str(data), "--output-dir", str(outputs),
             "--max-num-iterations", str(params.max_iterations), "--viewer.quit-on-train-completion", "True",
             "--timestamp", "run", "nerfstudio-data", "--orientation-method", "none", "--center-method", "none",
             "--auto-scale-poses", "False"]
    _call(train, params.timeout_s)
    configs = sorted(outputs.rglob("config.yml"))
    if not configs:
        raise BackendUnavailable(f"ns-train wrote no config.yml under {outputs}")
    export = work / "export"
    _call(["ns-export", "pointcloud", "--load-config", str(configs[0]), "--output-dir", str(export),
           "--num-points", str(params.num_points), "--remove-outliers", "False"], params.timeout_s)
    dataparser = next(iter(sorted(configs[0].parent.rglob("dataparser_transforms.json"))), None)
    return read_export(export / "point_cloud.ply", dataparser)


def _call(command: list[str], timeout: float) -> None:
    log.info("running %s", " ".join(command))
    completed = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    if completed.returncode != 0:
        raise BackendUnavailable(f"{command[0]} failed ({completed.returncode}): {completed.stderr[-2000:]}")
