"""One capture loader (one-line errors naming file and field) and one rig view cutter."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from roomflow.core.contracts.capture import CaptureManifest, FrameRecord, load_capture
from roomflow.core.contracts.job import StageJob
from roomflow.core.errors import InputError
from roomflow.core.execute import execute_job
from roomflow.core.geometry.rig import RigParams, cut_frame, view_name, write_rig_views
from roomflow.core.store.folder import FolderStore


def _capture(root: Path, frames: list[dict] | None = None) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    manifest = CaptureManifest(width=64, height=32, frames=[FrameRecord(index=i, image=f"frames/{i}.jpg") for i in range(4)])
    data = manifest.model_dump(mode="json")
    if frames is not None:
        data["frames"] = frames
    (root / "capture.json").write_text(json.dumps(data))
    return root


def test_load_capture_reads_a_valid_manifest(tmp_path):
    assert len(load_capture(_capture(tmp_path / "c")).frames) == 4
    assert load_capture(tmp_path / "absent", required=False) is None


def test_bad_field_is_one_line_naming_file_and_field(tmp_path):
    frames = [{"index": i, "image": f"frames/{i}.jpg"} for i in range(4)]
    frames[3]["yaw_deg"] = 12.0
    root = _capture(tmp_path / "c", frames)
    with pytest.raises(InputError) as caught:
        load_capture(root)
    message = caught.value.message
    assert "\n" not in message
    assert message.startswith(f"{root / 'capture.json'}: frames[3].yaw_deg: Extra inputs are not permitted")


def test_missing_manifest_and_broken_json(tmp_path):
    with pytest.raises(InputError, match=f"no capture.json in {tmp_path}"):
        load_capture(tmp_path)
    (tmp_path / "capture.json").write_text('{"width": 64,\n "height": }')
    with pytest.raises(InputError, match="capture.json: not JSON at line 2"):
        load_capture(tmp_path)


def test_stage_reports_a_bad_capture_as_an_input_error_not_internal(tmp_path):
    """Through a real stage (ingest): the job fails with kind 'input' and the one-line message."""
    root = _capture(tmp_path / "c", [{"index": 0, "image": "frames/0.jpg", "yaw_deg": 1.0}])
    store = FolderStore(tmp_path / "store")
    job = StageJob(job_id="j", run_id="r", stage="ingest", inputs={"capture": store.put_tree(root)}, params={})
    result = execute_job(job, store, show_bar=False)
    assert not result.ok and result.error_kind == "input", result
    assert "capture.json: frames[0].yaw_deg: Extra inputs are not permitted" in result.error


def test_rig_views_are_the_rig_cut_of_each_frame(tmp_path):
    """write_rig_views (the cutter sfm uses) writes exactly cut_frame's pixels, JPEG-encoded."""
    rng = np.random.default_rng(0)
    image = cv2.GaussianBlur((rng.random((128, 256, 3)) * 255).astype(np.uint8), (5, 5), 1.5)
    cv2.imwrite(str(tmp_path / "f.png"), image)
    rig = RigParams(size_px=48)
    written = write_rig_views([(7, tmp_path / "f.png")], rig, tmp_path / "views", quality=90)
    assert [(f, v) for f, v, _ in written] == [(7, k) for k in range(8)]
    for (_, view_index, path), expected in zip(written, cut_frame(image, rig)):
        assert path.name == view_name(7, view_index) + ".jpg"
        encoded = cv2.imencode(".jpg", expected, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes()
        assert path.read_bytes() == encoded
