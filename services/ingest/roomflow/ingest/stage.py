"""ingest: a 360 video or equirect frames -> sampled sharp frames (folder with frames.json)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from pydantic import Field

from roomflow.core.errors import InputError
from roomflow.core.contracts.frames import FRAMES_MANIFEST_NAME, FramesManifest, KeptFrame
from roomflow.ingest.sharpness import pick_sharpest, sample_windows, sharpness
from roomflow.ingest.sources import open_source
from roomflow.core.params import StageParams
from roomflow.core.stages import StageContext, stage


class IngestParams(StageParams):
    every_n: int | None = Field(default=None, ge=1, description=(
        "keep one frame per every_n source frames; default 30 for a video (METHOD: 1 per 20-42), "
        "1 (every frame) for a capture or image folder"))
    target_frames: int | None = Field(default=None, ge=1, description="keep about this many frames (overrides every_n)")
    metres_per_frame: float | None = Field(default=None, gt=0, description=(
        "keep one frame per this many metres of walk (overrides every_n and target_frames): the step is "
        "metres_per_frame / (walking_speed_m_s x frame interval); sources without frame times use every_n"))
    walking_speed_m_s: float = Field(default=0.5, gt=0, description=(
        "walking speed of the capture, m/s (synthetic captures are timed at 0.5 m/s along their walk)"))
    window: int = Field(default=7, ge=1, description="frames scored around each sample; the sharpest is kept")
    min_relative_sharpness: float = Field(default=0.3, ge=0, le=1, description=(
        "drop a kept frame whose sharpness is below this share of the median kept frame's (blurred)"))
    jpeg_quality: int = Field(default=95, ge=50, le=100)


def frame_interval_s(times: list[float | None]) -> float | None:
    """Median time between consecutive source frames, s (None without times)."""
    known = [t for t in times if t is not None]
    if len(known) < 2 or len(known) != len(times):
        return None
    gaps = np.diff(np.asarray(known, dtype=float))
    gaps = gaps[gaps > 0]
    return float(np.median(gaps)) if len(gaps) else None


@stage("ingest", version="2", params=IngestParams,
       inputs={"capture": "capture folder, a folder with a 360 MP4, or a folder of equirect frames"},
       outputs={"frames": "folder: frames.json + frames/*.jpg (equirect)"})
def ingest(ctx: StageContext, params: IngestParams) -> dict[str, Path]:
    """Sample sharp equirect frames from a 360 video or a folder of frames."""
    source = open_source(ctx.inputs["capture"])
    if source.count == 0:
        raise InputError(f"{ctx.inputs['capture']}: the source holds no frames")
    interval = frame_interval_s(source.times)
    if params.metres_per_frame and interval:
        step = max(1, int(round(params.metres_per_frame / (params.walking_speed_m_s * interval))))
    elif params.target_frames:
        step = max(1, source.count // params.target_frames)
    else:
        step = params.every_n or (30 if source.kind == "video" else 1)
    if params.metres_per_frame and not interval:
        ctx.log.warning("ingest: %s has no frame times; metres_per_frame ignored, keeping every %d", source.kind, step)
    windows = sample_windows(source.count, step, params.window)
    wanted = {position for window in windows for position in window}
    out = ctx.output_path("frames")
    (out / "frames").mkdir(parents=True, exist_ok=True)
    scores: dict[int, float] = {}
    kept_images: dict[int, Path] = {}
    width = height = 0
    pending = {}  # position -> image, only while its window is open
    for position, image in ctx.progress.track(source.read(wanted), total=len(wanted), desc="frames"):
        if image.shape[1] != 2 * image.shape[0]:
            raise InputError(f"frame {source.indices[position]} is {image.shape[1]}x{image.shape[0]}, not 2:1",
                             hint="ingest needs equirectangular 360 frames (width = 2 x height)")
        height, width = image.shape[:2]
        scores[position] = sharpness(image)
        pending[position] = image
        # write the window's current best; drop the rest so at most one window is in memory
        for window in windows:
            if position == window[-1]:
                best = max(window, key=lambda p: scores.get(p, -1.0))
                path = out / "frames" / f"frame_{source.indices[best]:06d}.jpg"
                cv2.imwrite(str(path), pending[best], [cv2.IMWRITE_JPEG_QUALITY, params.jpeg_quality])
                kept_images[best] = path
                pending = {p: im for p, im in pending.items() if p > position}
    scored_windows = [[p for p in window if p in scores] for window in windows]
    keep = [p for p in pick_sharpest(scores, scored_windows, params.min_relative_sharpness) if p in kept_images]
    for position, path in kept_images.items():
        if position not in keep:
            path.unlink()
    if not keep:
        raise InputError("ingest kept no frame", hint="the video may be shorter than one sampling window")
    frames = [KeptFrame(index=source.indices[p], image=f"frames/{kept_images[p].name}", sharpness=scores[p],
                        time_s=source.times[p]) for p in sorted(keep)]
    manifest = FramesManifest(source=source.kind, width=width, height=height, source_frames=source.count,
                              frames=frames)
    (out / FRAMES_MANIFEST_NAME).write_text(manifest.model_dump_json(indent=1))
    if interval:
        ctx.figures["metres_per_frame"] = round(step * params.walking_speed_m_s * interval, 3)
    ctx.figures.update(kept=len(frames), source_frames=source.count, step=step,
                       dropped_blurred=len(scored_windows) - len(keep))
    if source.warnings:
        ctx.figures["warnings"] = list(source.warnings)  # e.g. a truncated video: shown in the run report
    ctx.log.info("ingest: kept %d of %d frames (step %d)", len(frames), source.count, step)
    return {"frames": out}
