"""ingest -> sfm -> nerf on the synthetic `tiny` capture with real pycolmap and real SGBM, against truth."""

import json
import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from roomflow.core.errors import InputError
from roomflow.testing.stages import run_stage


@pytest.fixture(scope="module")
def tiny_capture(tmp_path_factory) -> Path:
    synth = pytest.importorskip("roomflow.synth.generate")
    out = tmp_path_factory.mktemp("tiny") / "capture"
    synth.synthesize(synth.SynthParams(preset="tiny", frames=8, width=1024, video=False, seed=0), out)
    return out


@pytest.mark.slow
def test_colmap_and_stereo_meet_the_accuracy_targets_on_tiny(tiny_capture, tmp_path):
    frames = run_stage("ingest", {"capture": tiny_capture}, tmp_path / "ingest")["frames"]
    events: list[str] = []
    sfm = run_stage("sfm", {"frames": frames, "capture": tiny_capture}, tmp_path / "sfm",
                    listener=lambda fraction, message: events.append(message), rig={"size_px": 400})
    report = json.loads(sfm["report"].read_text())
    assert report["registered_share"] >= 0.98
    # progress of every phase, counted while COLMAP works: 8 frames x 8 views extracted, pairs, frames registered
    assert "features (views) 64/64" in events and any(e.startswith("matching (view pairs) 1/") for e in events)
    assert "mapping (frames registered) 2/8" in events and "mapping (frames registered) 8/8" in events
    assert report["truth"]["centre_error_max_m"] < 0.02
    assert report["scale"]["source"] == "markers" and len(report["scale"]["markers"]) >= 3
    assert report["scale"]["markers_scale_error"] < 0.01
    assert report["truth"]["scale_error"] < 0.01  # the metric frame as applied (markers)
    assert report["truth"]["fit_rotation_deg"] < 1.0  # levelled and Manhattan-aligned like the truth
    assert report["truth"]["centre_error_raw_median_m"] < 0.05  # origin at the room's minimum corner
    cameras = json.loads(sfm["cameras"].read_text())
    assert cameras["frame"] == "room" and cameras["room_from_sfm"] is not None
    assert {v["image"] for v in cameras["views"]} <= {p.name for p in sfm["views"].iterdir()}
    nerf = run_stage("nerf", {"cameras": sfm["cameras"], "views": sfm["views"], "sparse": sfm["sparse"],
                              "capture": tiny_capture}, tmp_path / "nerf", stereo={"neighbours": 2})
    dense = json.loads(nerf["report"].read_text())
    assert dense["stereo"]["accepted"] >= 5 and dense["stereo"]["rejected"] >= 1  # rejection is exercised
    assert dense["points"] > 10_000
    assert dense["truth"]["raw"]["median_m"] < 0.02 and dense["truth"]["raw"]["within_5cm"] >= 0.9


def test_oracle_sfm_gives_the_true_cameras(tiny_capture, tmp_path):
    frames = run_stage("ingest", {"capture": tiny_capture}, tmp_path / "ingest", every_n=2, window=1)["frames"]
    sfm = run_stage("sfm", {"frames": frames, "capture": tiny_capture}, tmp_path / "sfm", backend="oracle",
                    rig={"size_px": 96})
    report = json.loads(sfm["report"].read_text())
    assert report["frames"] == 4 and report["truth"]["centre_error_raw_median_m"] < 1e-6
    cameras = json.loads(sfm["cameras"].read_text())
    assert sorted({v["frame_index"] for v in cameras["views"]}) == [0, 2, 4, 6]
    manifest = json.loads((tiny_capture / "capture.json").read_text())
    centre = np.asarray(manifest["frames"][2]["centre"])
    view = next(v for v in cameras["views"] if v["frame_index"] == 2)
    np.testing.assert_allclose(-np.asarray(view["rotation"]).T @ view["translation"], centre, atol=1e-9)


@pytest.mark.slow
def test_a_walk_that_breaks_fails_with_the_share_registered_and_what_to_try(tiny_capture, tmp_path):
    """The last 3 of 6 frames are mirrored (a room SIFT cannot match to the first: the walk breaks
    there), so at most half the views register: one line with the share, the frames left out and the fix.
    Mapped by GLOMAP (the mapper of large captures), which returns the two parts as separate models."""
    folder = tmp_path / "broken"
    folder.mkdir()
    for index in range(6):
        image = cv2.imread(str(tiny_capture / "frames" / f"frame_{index:04d}.jpg"))
        cv2.imwrite(str(folder / f"f{index}.jpg"), cv2.flip(image, 1) if index >= 3 else image)
    frames = run_stage("ingest", {"capture": folder}, tmp_path / "ingest", min_relative_sharpness=0)["frames"]
    with pytest.raises(InputError) as caught:
        run_stage("sfm", {"frames": frames}, tmp_path / "sfm", rig={"size_px": 256}, colmap={"mapper": "global"})
    line = str(caught.value)
    assert "\n" not in line
    assert re.match(r"SfM registered (\d+) of 48 views \((\d+)%; at least 98% needed\): frames [0-9, -]+ did not "
                    r"join the model \(fix: capture more frames per metre of walk", line), line
    assert int(re.match(r"SfM registered (\d+)", line).group(1)) <= 24


def test_textureless_frames_are_an_input_error(tmp_path):
    folder = tmp_path / "blank"
    folder.mkdir()
    for index in range(3):
        cv2.imwrite(str(folder / f"f{index}.jpg"), np.full((128, 256, 3), 127, np.uint8))
    frames = run_stage("ingest", {"capture": folder}, tmp_path / "ingest", min_relative_sharpness=0)["frames"]
    with pytest.raises(InputError, match="textureless"):
        run_stage("sfm", {"frames": frames}, tmp_path / "sfm", rig={"size_px": 64})


def test_watched_work_reports_its_progress_while_it_runs():
    """The phase runs in a thread; the caller's track sees the count rise before the work ends, every
    tick up to the total, and the work's exception."""
    import time

    from roomflow.sfm.colmap_rig import watched

    done: list[int] = []
    seen_while_running: list[bool] = []

    def work():
        for k in range(5):
            time.sleep(0.12)
            done.append(k)
        return "result"

    def track(items, total, desc):
        for index, item in enumerate(items):
            seen_while_running.append(len(done) < 5)
            yield item
        assert index + 1 == total == 5 and desc == "phase"

    assert watched(work, lambda: len(done), 5, "phase", track, interval_s=0.1) == "result"
    assert any(seen_while_running) and len(seen_while_running) == 5

    def failing():
        raise InputError("broken phase")

    with pytest.raises(InputError, match="broken phase"):
        watched(failing, lambda: 0, None, "phase", lambda items, **_: items)
