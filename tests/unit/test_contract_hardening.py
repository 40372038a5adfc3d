"""Contracts refuse what cannot be physical: NaN/inf anywhere, objects outside the shell in x, y or z,
objects larger than the room, clouds with non-finite points, inverted synth regions."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from roomflow.core.cli import main
from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.capture import CaptureManifest
from roomflow.core.contracts.loading import parse_model
from roomflow.core.contracts.scene import Scene
from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import make_cloud, open_cloud, save_cloud

NAN, INF = float("nan"), float("inf")


def scene_doc(**changes) -> dict:
    """A small valid scene (5 x 6 x 3 m room, one chair, one table, two vents, one standing person)."""
    doc = {
        "shell": {"size": [5.0, 6.0, 3.0]},
        "patches": [{"id": "s1", "kind": "supply", "centre": [1.5, 1.5], "size": [0.6, 0.6]},
                    {"id": "e1", "kind": "exhaust", "centre": [3.5, 4.5], "size": [0.6, 0.3]}],
        "objects": [{"id": "c1", "category": "chair", "template_id": "chair-four-leg",
                     "pose": {"position": [2.0, 2.0, 0.0], "yaw_deg": 90.0}, "size": [0.5, 0.5, 0.9]},
                    {"id": "t1", "category": "table", "template_id": "table-basic",
                     "pose": {"position": [2.5, 3.0, 0.0]}, "size": [1.2, 0.6, 0.74]}],
        "occupants": [{"id": "p1", "posture": "standing", "pose": {"position": [4.0, 1.0, 0.0]}}],
        "monitors": [{"id": "m1", "position": [2.5, 3.0, 1.1]}],
    }
    for path, value in changes.items():
        target = doc
        keys = path.split(".")
        for key in keys[:-1]:
            target = target[int(key)] if key.isdigit() else target[key]
        target[int(keys[-1]) if keys[-1].isdigit() else keys[-1]] = value
    return doc


def test_the_base_scene_is_valid():
    assert parse_model(Scene, scene_doc(), "scene.json").objects[0].id == "c1"


@pytest.mark.parametrize("path,value,field", [
    ("patches.0.centre", [NAN, 1.5], "patches[0].centre[0]"),
    ("patches.0.size", [NAN, 0.6], "patches[0].size[0]"),
    ("patches.0.velocity", [0.0, 0.0, NAN], "patches[0].velocity[2]"),
    ("patches.0.velocity", [0.0, INF, -0.5], "patches[0].velocity[1]"),
    ("objects.0.pose.yaw_deg", NAN, "objects[0].pose.yaw_deg"),
    ("objects.0.pose.matrix", [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, INF, 1]], "objects[0].pose.matrix[3][2]"),
    ("shell.size", [5.0, NAN, 3.0], "shell.size"),
    ("monitors.0.position", [2.5, 3.0, NAN], "monitors[0].position"),
])
def test_nan_and_infinity_are_refused_naming_the_field(path, value, field):
    with pytest.raises(InputError) as caught:
        parse_model(Scene, scene_doc(**{path: value}), "scene.json")
    assert field in caught.value.message and "finite" in caught.value.message


@pytest.mark.parametrize("path,value,words", [
    ("objects.0.pose.position", [2.0, 2.0, 50.0], "z = 50.0"),
    ("objects.0.pose.position", [2.0, 2.0, -1.0], "z = -1.0"),
    ("objects.0.pose.position", [2.0, 2.0, 2.5], "z = 2.5"),  # top at 3.4 m under a 3 m ceiling
    ("objects.1.size", [40.0, 0.6, 0.74], "does not fit"),
    ("objects.1.size", [1.2, 0.6, 4.0], "does not fit"),
    ("occupants.0.pose.position", [4.0, 1.0, 7.0], "occupants[0]"),
    ("occupants.0.pose.position", [9.0, 1.0, 0.0], "occupants[0]"),
    ("patches.1.centre", [4.9, 4.5], "patches[1]"),
])
def test_objects_occupants_and_patches_must_lie_inside_the_shell(path, value, words):
    with pytest.raises(InputError, match=re_escape(words)):
        parse_model(Scene, scene_doc(**{path: value}), "scene.json")


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


def test_small_overhangs_within_the_tolerance_are_accepted():
    """Fitting noise: an object 5 cm below the floor or a cabinet touching the ceiling is fine."""
    parse_model(Scene, scene_doc(**{"objects.0.pose.position": [2.0, 2.0, -0.05]}), "scene.json")
    parse_model(Scene, scene_doc(**{"objects.1.size": [1.2, 0.6, 3.0]}), "scene.json")


def test_camera_and_capture_numbers_must_be_finite():
    view = {"name": "v", "image": "v.jpg", "width": 8, "height": 8, "fx": 4.0, "fy": 4.0, "cx": 4.0, "cy": 4.0,
            "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "translation": [0.0, NAN, 0.0]}
    with pytest.raises(InputError, match=re_escape("views[0].translation[1]")):
        parse_model(CameraSet, {"views": [view]}, "cameras.json")
    with pytest.raises(InputError, match="finite"):
        parse_model(CameraSet, {"views": [{**view, "translation": [0, 0, 0], "cx": INF}]}, "cameras.json")
    capture = {"width": 64, "height": 32, "frames": [{"index": 0, "image": "frames/frame_0000.jpg", "time_s": NAN}]}
    with pytest.raises(InputError, match=re_escape("frames[0].time_s")):
        parse_model(CaptureManifest, capture, "capture.json")
    with pytest.raises(InputError, match="fps"):
        parse_model(CaptureManifest, {**capture, "frames": [], "fps": INF}, "capture.json")


@pytest.mark.parametrize("image", ["../../etc/passwd", "/etc/passwd", "frames\\f.jpg", ""])
def test_capture_and_camera_image_paths_stay_inside_the_capture(image):
    capture = {"width": 64, "height": 32, "frames": [{"index": 0, "image": image}]}
    with pytest.raises(InputError, match=re_escape("frames[0].image")):
        parse_model(CaptureManifest, capture, "capture.json")


def test_a_cloud_with_nan_points_is_refused_with_the_count(tmp_path):
    xyz = np.random.default_rng(1).uniform(0, 3, (1000, 3)).astype(np.float32)
    good = save_cloud(tmp_path / "good.npy", make_cloud(xyz))
    assert len(open_cloud(good)) == 1000
    xyz[[3, 500, 999], [0, 2, 1]] = [np.nan, np.inf, -np.inf]
    with pytest.raises(InputError, match="3 of 1000 points have a NaN or infinite"):
        save_cloud(tmp_path / "bad.npy", make_cloud(xyz))
    np.save(tmp_path / "raw.npy", make_cloud(xyz))  # written by another tool
    with pytest.raises(InputError, match="3 of 1000 points"):
        open_cloud(tmp_path / "raw.npy")


def test_voxeldown_refuses_a_nan_cloud_in_one_line(tmp_path, capsys):
    xyz = np.random.default_rng(2).uniform(0, 3, (500, 3)).astype(np.float32)
    xyz[7, 1] = np.nan
    np.save(tmp_path / "cloud.npy", make_cloud(xyz))
    code = main(["stage", "voxeldown", "--in", f"cloud={tmp_path / 'cloud.npy'}", "--store", str(tmp_path / "s"),
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "1 of 500 points have a NaN" in err and "Traceback" not in err
    assert f"{tmp_path / 'cloud.npy'}: 1 of 500" in err  # the user's own file, not the stage's work copy
    assert not (tmp_path / "out").exists()


def test_evaluate_with_a_nan_vent_centre_is_one_line_not_a_traceback(tmp_path, capsys):
    pytest.importorskip("roomflow.evaluate.cli")
    truth = tmp_path / "truth.json"
    pred = tmp_path / "pred.json"
    truth.write_text(json.dumps(scene_doc()))
    pred.write_text(json.dumps(scene_doc(**{"patches.0.centre": [NAN, 1.5]})).replace("NaN", "NaN"))
    assert "NaN" in pred.read_text()  # Python's json writes NaN, as a careless tool would
    code = main(["evaluate", "--truth", str(truth), "--pred", str(pred)])
    err = capsys.readouterr().err
    assert code == 2 and "patches[0].centre[0]" in err and "finite" in err and "Traceback" not in err


def test_synth_spec_nan_position_is_a_number_error_and_an_inverted_region_is_refused():
    synth = pytest.importorskip("roomflow.synth.spec")
    base = {"name": "r", "size": [5.0, 6.0, 3.0]}
    with pytest.raises(InputError, match="finite number") as caught:
        synth.parse_spec({**base, "objects": [{"category": "table", "template_id": "t", "position": [NAN, 1.0]}]})
    assert "overlap" not in caught.value.message
    region = {"x0": 4.0, "y0": 1.0, "x1": 1.0, "y1": 5.0}
    with pytest.raises(InputError, match="inverted"):
        synth.parse_spec({**base, "layouts": [{"kind": "chair-rows", "region": region, "rows": 2, "chairs_per_row": 2}]})
    with pytest.raises(InputError, match="outside the room"):
        synth.parse_spec({**base, "vents": [{"kind": "supply", "centre": [9.0, 1.0]}]})
    assert math.isfinite(synth.parse_spec(base).size[0])
