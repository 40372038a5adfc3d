"""ingest: sharp-frame sampling from a video and from frame folders; clear errors for bad input."""

import json

import cv2
import numpy as np
import pytest

from roomflow.core.errors import InputError
from roomflow.ingest.sharpness import pick_sharpest, sample_windows, sharpness
from roomflow.testing.stages import run_stage


def textured_frame(rng, width=256) -> np.ndarray:
    noise = rng.random((width // 2 // 4, width // 4, 3))
    return (cv2.resize(noise, (width, width // 2), interpolation=cv2.INTER_NEAREST) * 255).astype(np.uint8)


def test_window_keeps_the_sharpest_and_drops_blurred_outliers():
    assert sample_windows(10, 5, 3) == [[0, 1], [4, 5, 6]]
    scores = {0: 5.0, 1: 9.0, 4: 1.0, 5: 0.5, 6: 0.2}
    assert pick_sharpest(scores, [[0, 1], [4, 5, 6]], 0.0) == [1, 4]
    assert pick_sharpest(scores, [[0, 1], [4, 5, 6]], 0.5) == [1]  # 1.0 < 0.5 x median(9, 1) = 2.5
    rng = np.random.default_rng(0)
    frame = textured_frame(rng)
    assert sharpness(cv2.GaussianBlur(frame, (0, 0), 3)) < 0.2 * sharpness(frame)


def test_video_sampling_skips_blurred_frames_and_keeps_source_indices(tmp_path):
    rng = np.random.default_rng(1)
    video = tmp_path / "cap" / "walk.mp4"
    video.parent.mkdir()
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 10.0, (256, 128))
    blurred = {9, 10, 11, 19}  # every frame around sample 10 except 8 and 12 is blurred; 19 too
    for index in range(30):
        frame = textured_frame(rng)
        writer.write(cv2.GaussianBlur(frame, (0, 0), 4) if index in blurred else frame)
    writer.release()
    out = run_stage("ingest", {"capture": video.parent}, tmp_path / "work", every_n=10, window=5)
    manifest = json.loads((out["frames"] / "frames.json").read_text())
    indices = [f["index"] for f in manifest["frames"]]
    assert len(indices) == 3 and indices[0] in (0, 1, 2) and indices[1] in (8, 12) and indices[2] != 19
    assert manifest["source"] == "video" and manifest["source_frames"] == 30
    for record in manifest["frames"]:
        assert (out["frames"] / record["image"]).is_file()
        assert record["time_s"] == pytest.approx(record["index"] / 10.0)
    assert len(list((out["frames"] / "frames").iterdir())) == 3  # no leftover candidates


def test_frames_per_metre_of_walk_from_a_video_and_a_synthetic_capture(tmp_path):
    """10 fps at 0.5 m/s is 5 cm per frame: 0.4 m per kept frame keeps every 8th; a synthetic capture's
    times follow its walk's spacing, so asking for twice its spacing keeps every other frame."""
    rng = np.random.default_rng(4)
    video = tmp_path / "cap" / "walk.mp4"
    video.parent.mkdir()
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 10.0, (256, 128))
    for _ in range(40):
        writer.write(textured_frame(rng))
    writer.release()
    out = run_stage("ingest", {"capture": video.parent}, tmp_path / "work", metres_per_frame=0.4, window=1)
    assert [f["index"] for f in json.loads((out["frames"] / "frames.json").read_text())["frames"]] == [0, 8, 16, 24, 32]
    from roomflow.core.contracts.scene import RoomShell
    from roomflow.synth.generate import SynthParams, synthesize
    from roomflow.synth.path import serpentine
    from roomflow.synth.spec import preset_spec

    synthesize(SynthParams(preset="tiny", frames=6, width=64, video=False), tmp_path / "tiny")
    spec = preset_spec("tiny")
    walk = np.linalg.norm(np.diff(serpentine(RoomShell(size=spec.size), spec.path), axis=0), axis=1).sum()
    spacing = walk / 6  # m between the 6 frames
    out = run_stage("ingest", {"capture": tmp_path / "tiny"}, tmp_path / "w2", metres_per_frame=2 * spacing, window=1)
    assert [f["index"] for f in json.loads((out["frames"] / "frames.json").read_text())["frames"]] == [0, 2, 4]


def test_target_count_on_an_image_folder(tmp_path):
    rng = np.random.default_rng(2)
    folder = tmp_path / "pano"
    folder.mkdir()
    for index in range(12):
        cv2.imwrite(str(folder / f"img_{index:02d}.jpg"), textured_frame(rng))
    out = run_stage("ingest", {"capture": folder}, tmp_path / "work", target_frames=4, window=1)
    manifest = json.loads((out["frames"] / "frames.json").read_text())
    assert [f["index"] for f in manifest["frames"]] == [0, 3, 6, 9]


def test_undecodable_video_and_non_equirect_frames_are_input_errors(tmp_path):
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "video.mp4").write_bytes(b"\x00\x00\x00\x18ftypmp42 this is not a video" * 10)
    with pytest.raises(InputError, match="cannot decode the video"):
        run_stage("ingest", {"capture": broken}, tmp_path / "w1")
    square = tmp_path / "square"
    square.mkdir()
    cv2.imwrite(str(square / "a.jpg"), np.zeros((64, 64, 3), np.uint8))
    with pytest.raises(InputError, match="not 2:1"):
        run_stage("ingest", {"capture": square}, tmp_path / "w2")
