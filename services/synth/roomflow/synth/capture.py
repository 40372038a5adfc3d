"""Write a synthetic capture folder exactly as roomflow.core.contracts.capture documents it.

The folder is assembled in a sibling temporary directory and renamed into place at the end, so a
failure never leaves a half-written capture behind.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from roomflow.core.contracts.capture import CAPTURE_MANIFEST_NAME, CaptureManifest, FrameRecord
from roomflow.core.errors import InputError
from roomflow.core.progress import Progress
from roomflow.synth.layout import SynthRoom
from roomflow.synth.path import camera_path
from roomflow.synth.render import CATEGORIES, RoomRenderer
from roomflow.synth.spec import RoomSpec

log = logging.getLogger(__name__)

#: the walk is timed at this speed: frame times and the video's frame rate follow from the frames'
#: spacing (fps = speed / spacing), so ingest's metres_per_frame finds the spacing again
WALKING_SPEED_M_S = 0.5


def walk_fps(shell, path_spec, frames: int) -> float:
    """Frame rate (1/s) of a capture whose ``frames`` are spread evenly along its walk at WALKING_SPEED_M_S."""
    from roomflow.synth.path import serpentine

    length = float(np.linalg.norm(np.diff(serpentine(shell, path_spec), axis=0), axis=1).sum())
    return WALKING_SPEED_M_S * frames / max(length, 1e-6)


def ffmpeg_binary() -> str:
    """Path of an ffmpeg executable (imageio-ffmpeg's, else the system's)."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # noqa: BLE001 - fall back to PATH
        found = shutil.which("ffmpeg")
        if not found:
            raise InputError("ffmpeg is not available to write video.mp4", hint="install ffmpeg or pass video=False")
        return found


def write_video(frames_dir: Path, out_path: Path, fps: float) -> None:
    """Encode frames/frame_%04d.jpg as an H.264 MP4 (yuv420p)."""
    command = [ffmpeg_binary(), "-y", "-loglevel", "error", "-framerate", f"{fps}", "-i",
               str(frames_dir / "frame_%04d.jpg"), "-c:v", "libx264", "-preset", "veryfast", "-pix_fmt", "yuv420p", "-crf", "18", str(out_path)]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(f"ffmpeg failed: {result.stderr.strip()[:500]}")


def render_capture(room: SynthRoom, spec: RoomSpec, out_dir: Path, *, frames: int, width: int, seed: int,
                   progress: Progress | None = None, preset: str | None = None, video: bool = True,
                   jpeg_quality: int = 92) -> tuple[CaptureManifest, dict[str, float]]:
    """Render every frame of the walk and write the capture folder; returns (manifest, timings in s)."""
    if width < 64 or width % 4:
        raise InputError(f"equirect width {width} px must be a multiple of 4 and at least 64", hint="e.g. --width 2048")
    if frames < 1:
        raise InputError("frames must be at least 1", hint="e.g. --frames 40")
    out_dir = Path(out_dir)
    if out_dir.exists() and any(out_dir.iterdir()):
        raise InputError(f"output folder {out_dir} exists and is not empty", hint="give a new --out folder or remove it")
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    progress = progress or Progress("synth", show_bar=False)
    timings: dict[str, float] = {}
    started = time.perf_counter()
    renderer = RoomRenderer(room, seed=seed)
    timings["setup_s"] = time.perf_counter() - started
    poses = camera_path(room.scene.shell, spec.path, frames, np.random.default_rng([seed, 5]), renderer.distance)
    fps = walk_fps(room.scene.shell, spec.path, frames)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    staging.chmod(0o755)
    try:
        for folder in ("frames", "truth/depth", "truth/labels"):
            (staging / folder).mkdir(parents=True)
        records, render_s = [], 0.0
        for index in progress.track(range(frames), desc="frames"):
            centre, rotation = poses[index]
            tick = time.perf_counter()
            rendering = renderer.render(centre, rotation, width, noise_seed=index)
            render_s += time.perf_counter() - tick
            name = f"frame_{index:04d}"
            cv2.imwrite(str(staging / "frames" / f"{name}.jpg"), cv2.cvtColor(rendering.rgb, cv2.COLOR_RGB2BGR),
                        [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
            np.save(staging / "truth" / "depth" / f"{name}.npy", rendering.depth)
            np.savez_compressed(staging / "truth" / "labels" / f"{name}.npz", instance=rendering.instance,
                                category=rendering.category)
            records.append(FrameRecord(index=index, image=f"frames/{name}.jpg", time_s=index / fps,
                                       centre=tuple(float(c) for c in centre), world_from_pano=rotation.tolist(),
                                       depth=f"truth/depth/{name}.npy", labels=f"truth/labels/{name}.npz"))
        timings["render_s"] = render_s
        timings["per_frame_s"] = render_s / frames
        if video:
            tick = time.perf_counter()
            write_video(staging / "frames", staging / "video.mp4", fps)
            timings["video_s"] = time.perf_counter() - tick
        (staging / "truth" / "scene.json").write_text(room.scene.model_dump_json(indent=1))
        manifest = CaptureManifest(kind="synthetic", preset=preset, seed=seed, width=width, height=width // 2,
                                   fps=fps, video="video.mp4" if video else None, frames=records,
                                   categories=list(CATEGORIES), markers=room.markers, truth_scene="truth/scene.json",
                                   room_height_m=room.scene.shell.size[2])
        (staging / CAPTURE_MANIFEST_NAME).write_text(manifest.model_dump_json(indent=1))
        if out_dir.exists():
            out_dir.rmdir()
        os.replace(staging, out_dir)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    timings["total_s"] = time.perf_counter() - started
    log.info("synth: %d frames %dx%d in %.1f s (%.2f s/frame)", frames, width, width // 2, timings["total_s"],
             timings["per_frame_s"])
    return manifest, timings
