"""Where the equirect frames of an ingest input come from: a capture folder, a video, or images."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from roomflow.core.contracts.capture import CAPTURE_MANIFEST_NAME, IMAGE_SUFFIXES, VIDEO_SUFFIXES, load_capture
from roomflow.core.errors import InputError

log = logging.getLogger("roomflow.ingest")
#: fewest decodable frames the pipeline can use (two views to triangulate)
MIN_FRAMES = 2


@dataclass
class FrameSource:
    """Frames addressed by position 0..count-1, each with its source index and optional time (s)."""

    kind: str  # capture | video | images
    indices: list[int]
    times: list[float | None]
    images: list[Path] | None = None  # image files (capture/images kinds)
    video: Path | None = None
    claimed_frames: int | None = None  # video: the frame count the container states
    warnings: list[str] = field(default_factory=list)

    @property
    def count(self) -> int:
        return len(self.indices)

    def read(self, positions: set[int]) -> Iterator[tuple[int, np.ndarray]]:
        """Yield (position, BGR image) for the wanted positions, in order (video: one sequential pass)."""
        if self.images is not None:
            for position in sorted(positions):
                image = cv2.imread(str(self.images[position]), cv2.IMREAD_COLOR)
                if image is None:
                    raise InputError(f"cannot read frame image {self.images[position]}",
                                     hint="frames must be JPEG or PNG equirect images")
                yield position, image
            return
        capture = cv2.VideoCapture(str(self.video))
        try:
            last = max(positions) if positions else -1
            for position in range(last + 1):
                if position not in positions:
                    if not capture.grab():
                        break
                    continue
                ok, image = capture.read()
                if not ok:
                    log.warning("%s: frame %d does not decode: the frames after it are skipped", self.video, position)
                    break
                yield position, image
        finally:
            capture.release()


def _video_source(path: Path) -> FrameSource:
    """A video's frames, counted by decoding them (a truncated file's container still claims them all)."""
    capture = cv2.VideoCapture(str(path))
    try:
        ok, first = capture.read() if capture.isOpened() else (False, None)
        claimed = int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) if capture.isOpened() else 0
        if (not ok or first is None) and claimed <= 0:
            raise InputError(f"cannot decode the video {path}",
                             hint="give an H.264/H.265 MP4 of equirect frames (check it with `ffprobe`)")
        fps = capture.get(cv2.CAP_PROP_FPS) or 30.0
        count = 1 if ok and first is not None else 0
        while count and capture.grab():  # one decoding pass: the frames that really decode
            count += 1
    finally:
        capture.release()
    source = FrameSource("video", list(range(count)), [i / fps for i in range(count)], video=path,
                         claimed_frames=claimed if claimed > 0 else None)
    if claimed > count:
        text = (f"{path}: only {count} of the {claimed} frames its container lists decode (the file is cut short "
                "or damaged): using those")
        log.warning("%s", text)
        source.warnings.append(text)
    if count < MIN_FRAMES:
        raise InputError(f"{path}: only {count} frame(s) decode{f' of the {claimed} listed' if claimed > count else ''}; "
                         f"the pipeline needs at least {MIN_FRAMES}",
                         hint="copy the whole video again (it looks truncated) or record a longer walk")
    return source


def open_source(folder: Path) -> FrameSource:
    """The frames of an ingest input: capture.json frames, else a video file, else image files."""
    folder = Path(folder)
    if folder.is_file() and folder.suffix.lower() in VIDEO_SUFFIXES:
        return _video_source(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a capture folder or a video", hint="give a folder or an .mp4 file")
    manifest_path = folder / CAPTURE_MANIFEST_NAME
    if manifest_path.is_file():
        manifest = load_capture(folder)
        images = [folder / record.image for record in manifest.frames]
        if manifest.frames and all(path.is_file() for path in images):
            return FrameSource("capture", [r.index for r in manifest.frames], [r.time_s for r in manifest.frames],
                               images=images)
        if manifest.video and (folder / manifest.video).is_file():
            return _video_source(folder / manifest.video)
        raise InputError(f"{manifest_path}: its frame images and its video are missing",
                         hint="the capture folder must hold frames/*.jpg or the video it lists")
    videos = sorted(p for p in folder.iterdir() if p.suffix.lower() in VIDEO_SUFFIXES)
    if videos:
        return _video_source(videos[0])
    images = sorted(p for p in folder.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES)
    if not images:
        raise InputError(f"{folder}: no capture.json, video or equirect images found",
                         hint="give a capture folder, a folder with a 360 MP4, or a folder of equirect JPEGs")
    return FrameSource("images", list(range(len(images))), [None] * len(images), images=images)
