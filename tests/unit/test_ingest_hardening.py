"""Ingest counts the frames a video really decodes: a truncated file warns, too few frames is refused."""

from __future__ import annotations

import logging
import subprocess
from pathlib import Path

import numpy as np
import pytest

from roomflow.core.errors import InputError

sources = pytest.importorskip("roomflow.ingest.sources")
imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")


def faststart_mp4(path: Path, frames: int = 30, width: int = 256, height: int = 128) -> Path:
    """An H.264 MP4 with the index (moov) first, as phones and web exports write them; noisy frames."""
    rng = np.random.default_rng(0)
    raw = rng.integers(0, 255, (frames, height, width, 3), dtype=np.uint8).tobytes()
    subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                    "-s", f"{width}x{height}", "-r", "30", "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p",
                    "-g", "1", "-movflags", "+faststart", str(path)], input=raw, check=True)
    return path


def cut(path: Path, fraction: float) -> Path:
    data = path.read_bytes()
    target = path.with_name(f"cut{int(fraction * 100)}.mp4")
    target.write_bytes(data[:int(len(data) * fraction)])
    return target


def test_a_whole_video_counts_all_its_frames_without_warning(tmp_path, caplog):
    with caplog.at_level(logging.WARNING, logger="roomflow.ingest"):
        source = sources.open_source(faststart_mp4(tmp_path / "v.mp4"))
    assert source.count == 30 and source.warnings == [] and not caplog.records


def test_a_video_cut_at_60_percent_counts_what_decodes_and_warns(tmp_path, caplog):
    video = cut(faststart_mp4(tmp_path / "v.mp4"), 0.6)
    with caplog.at_level(logging.WARNING, logger="roomflow.ingest"):
        source = sources.open_source(video)
    assert 2 <= source.count < 30 and source.claimed_frames == 30
    assert f"only {source.count} of the 30 frames" in caplog.text and "cut short" in caplog.text
    read = [position for position, _ in source.read(set(range(source.count)))]
    assert read == list(range(source.count))  # every counted frame really decodes


def test_a_video_with_fewer_than_two_decodable_frames_is_refused_with_the_count(tmp_path):
    for fraction in (0.03, 0.06):  # the index and no frame, or about one frame
        with pytest.raises(InputError, match=r"only [01] frame\(s\) decode of the 30 listed; the pipeline needs at "
                                             r"least 2"):
            sources.open_source(cut(faststart_mp4(tmp_path / "v.mp4"), fraction))
