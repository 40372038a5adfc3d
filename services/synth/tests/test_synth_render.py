"""The tiny preset renders into a contract-conformant capture whose truth agrees with the geometry."""

import json

import cv2
import numpy as np
import pytest

from roomflow.core import assets
from roomflow.core.contracts.capture import CaptureManifest
from roomflow.core.contracts.scene import Scene
from roomflow.core.geometry.equirect import equirect_rays
from roomflow.core.geometry.rig import RigParams, cut_frame, rig_camera_views
from roomflow.core.stages import get_stage
from roomflow.testing.stages import stage_context
from roomflow.synth.capture import render_capture
from roomflow.synth.layout import build_room
from roomflow.synth.path import upright_world_from_pano
from roomflow.synth.render import CATEGORY_INDEX, RoomRenderer
from roomflow.synth.spec import preset_spec

WIDTH = 384


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    spec = preset_spec("tiny")
    room = build_room(spec, seed=3)
    out = tmp_path_factory.mktemp("cap") / "tiny"
    manifest, _ = render_capture(room, spec, out, frames=3, width=WIDTH, seed=3, preset="tiny")
    return out, manifest, room


def _frame(out, record):
    depth = np.load(out / record.depth)
    labels = np.load(out / record.labels)
    rays = equirect_rays(WIDTH, WIDTH // 2) @ np.asarray(record.world_from_pano).T
    points = np.asarray(record.centre) + rays * depth[..., None]
    return depth, labels["instance"], labels["category"], points


def test_capture_folder_follows_the_contract(capture):
    out, manifest, room = capture
    loaded = CaptureManifest.model_validate_json((out / "capture.json").read_text())
    assert loaded == manifest and len(loaded.frames) == 3 and (loaded.width, loaded.height) == (WIDTH, WIDTH // 2)
    scene = Scene.model_validate_json((out / "truth" / "scene.json").read_text())
    assert scene == room.scene and len(loaded.markers) == 4
    for record in loaded.frames:
        image = cv2.imread(str(out / record.image))
        assert image.shape == (WIDTH // 2, WIDTH, 3)
        depth = np.load(out / record.depth)
        assert depth.dtype == np.float32 and depth.shape == (WIDTH // 2, WIDTH) and depth.min() > 0
        labels = np.load(out / record.labels)
        assert labels["instance"].dtype == np.int32 and labels["category"].dtype == np.uint8
        rotation = np.asarray(record.world_from_pano)
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
        assert rotation[2, 1] < -0.98  # upright: pano y points (nearly) at -z world
        assert abs(record.centre[2] - 1.4) < 0.1
    video = cv2.VideoCapture(str(out / "video.mp4"))
    assert int(video.get(cv2.CAP_PROP_FRAME_COUNT)) == 3 and int(video.get(cv2.CAP_PROP_FRAME_WIDTH)) == WIDTH
    assert not list(out.parent.glob(".tiny.*"))  # no staging folder left behind


def test_depth_lands_on_the_labelled_structure(capture):
    out, manifest, room = capture
    lx, ly, h = room.scene.shell.size
    for record in manifest.frames:
        _, instance, category, points = _frame(out, record)
        floor = points[category == CATEGORY_INDEX["floor"]]
        ceiling = points[(category == CATEGORY_INDEX["ceiling"]) | (category == CATEGORY_INDEX["vent"])]
        wall = points[np.isin(category, [CATEGORY_INDEX[c] for c in ("wall", "door", "window", "marker")])]
        assert len(floor) > 1000 and len(ceiling) > 1000 and len(wall) > 1000
        np.testing.assert_allclose(floor[:, 2], 0.0, atol=2e-3)
        np.testing.assert_allclose(ceiling[:, 2], h, atol=2e-3)
        to_wall = np.min(np.abs(np.stack([wall[:, 0], lx - wall[:, 0], wall[:, 1], ly - wall[:, 1]])), axis=0)
        assert to_wall.max() < 2e-3
        assert np.all(instance[category == CATEGORY_INDEX["wall"]] == 0)


def test_horizontal_ray_to_a_wall_has_the_known_distance():
    room = build_room(preset_spec("tiny"), seed=0)
    renderer = RoomRenderer(room)
    centre = np.array([1.0, 3.0, 1.6])  # clear line of sight to the wall x = 0 at 1.6 m height
    rendering = renderer.render(centre, upright_world_from_pano(np.pi), 512)  # facing -x: image centre looks at x0
    row, col = 128, 256  # pixel centre (256.5, 128.5) is 0.35 deg off the forward axis
    ray = equirect_rays(512, 256)[row, col] @ upright_world_from_pano(np.pi).T
    assert rendering.depth[row, col] == pytest.approx(centre[0] / -ray[0], abs=1e-4)
    assert rendering.category[row, col] == CATEGORY_INDEX["wall"]


def test_instance_pixels_fall_inside_their_object(capture):
    out, manifest, room = capture
    objects = room.scene.objects
    seen = set()
    for record in manifest.frames:
        _, instance, category, points = _frame(out, record)
        for k in np.unique(instance[instance > 0]):
            obj = objects[k - 1]
            assert np.all(category[instance == k] == CATEGORY_INDEX[obj.category])
            local = (points[instance == k] - obj.pose.position) @ obj.pose.to_matrix()[:3, :3]
            bounds = assets.object_mesh(obj.model_copy(update={"pose": obj.pose.model_copy(
                update={"position": (0.0, 0.0, 0.0), "yaw_deg": 0.0})})).bounds
            assert np.all(local >= bounds[0] - 0.01) and np.all(local <= bounds[1] + 0.01), obj.id
            seen.add(obj.id)
    assert len(seen) == len(objects)  # every chair and the table is seen from the walk


def test_aruco_markers_are_detected_where_their_true_corners_project():
    room = build_room(preset_spec("tiny"), seed=0)
    renderer = RoomRenderer(room)
    marker = next(m for m in room.markers if abs(m.corners[0][0]) < 1e-9)  # the marker on wall x = 0
    centre_m = np.mean(np.asarray(marker.corners), axis=0)
    centre = np.array([1.1, centre_m[1] + 0.2, 1.45])
    world_from_pano = upright_world_from_pano(np.pi)
    rgb = renderer.render(centre, world_from_pano, 1536).rgb
    rig = RigParams(views_per_ring=4, ring_pitches_deg=(0.0,), fov_deg=90.0, size_px=640)
    views = rig_camera_views(0, world_from_pano, centre, rig)
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))
    found = {}
    for view, image in zip(views, cut_frame(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), rig)):
        corners, ids, _ = detector.detectMarkers(image)
        for marker_corners, marker_id in zip(corners, [] if ids is None else ids.ravel()):
            found[int(marker_id)] = (view, marker_corners.reshape(4, 2))
    assert marker.id in found
    view, detected = found[marker.id]
    projected, depth = view.project(np.asarray(marker.corners))
    assert np.all(depth > 0)
    assert np.abs(detected - projected).max() < 2.0  # px: same corners, same (OpenCV) order


def test_synth_stage_writes_the_capture_output(tmp_path):
    spec = get_stage("synth")
    ctx = stage_context("synth", {}, tmp_path)
    params = spec.params_model(preset="tiny", frames=2, width=128, video=False)
    outputs = spec.func(ctx, params)
    manifest = json.loads((outputs["capture"] / "capture.json").read_text())
    assert len(manifest["frames"]) == 2 and manifest["video"] is None
    assert ctx.figures["objects_chair"] == 4 and ctx.figures["objects_table"] == 1


def test_rendered_occupants_get_their_instance_and_person_category():
    from roomflow.synth.spec import parse_spec

    data = preset_spec("tiny").model_dump(mode="json")
    data["occupants"] = {"seated": 1, "standing": [[2.5, 0.5, 90.0]], "rendered": True}
    room = build_room(parse_spec(data), seed=0)
    renderer = RoomRenderer(room)
    rendering = renderer.render(np.array([0.6, 2.9, 1.5]), upright_world_from_pano(-np.pi / 3), 256)
    objects = len(room.scene.objects)
    for j in range(2):
        pixels = rendering.instance == objects + j + 1
        assert pixels.sum() > 20, f"occupant {j} not visible"
        assert np.all(rendering.category[pixels] == CATEGORY_INDEX["person"])


def test_camera_walk_goes_back_and_forth_across_the_width():
    from roomflow.synth.path import camera_path

    spec = preset_spec("classroom-mixed")
    room = build_room(spec, seed=0)
    poses = camera_path(room.scene.shell, spec.path, 40, np.random.default_rng(0))
    centres = np.array([c for c, _ in poses])
    assert np.all(np.diff(centres[:, 1]) > -0.2)  # slides along the length, never far back
    forward_x = np.array([r[0, 2] for _, r in poses])  # pano +z (walking direction) in world x
    lanes = np.sign(forward_x[np.abs(forward_x) > 0.7])
    assert np.count_nonzero(np.diff(lanes)) >= 4  # direction across the width flips lane after lane
    assert np.all(np.abs(centres[:, 2] - 1.4) < 0.15)


def test_sift_matches_between_two_frames_obey_the_true_epipolar_geometry():
    room = build_room(preset_spec("tiny"), seed=0)
    renderer = RoomRenderer(room)
    rig = RigParams(size_px=480)
    poses = [(np.array([1.0, 0.8, 1.4]), upright_world_from_pano(0.2)),
             (np.array([1.4, 0.9, 1.42]), upright_world_from_pano(0.3))]
    images, views = [], []
    for index, (centre, rotation) in enumerate(poses):
        gray = cv2.cvtColor(renderer.render(centre, rotation, 1024).rgb, cv2.COLOR_RGB2GRAY)
        images.append(cut_frame(gray, rig))
        views.append(rig_camera_views(index, rotation, centre, rig))
    sift, matcher = cv2.SIFT_create(), cv2.BFMatcher()
    matched = consistent = 0
    for k in range(len(views[0])):
        a, b = views[0][k], views[1][k]
        ka, da = sift.detectAndCompute(images[0][k], None)
        kb, db = sift.detectAndCompute(images[1][k], None)
        if da is None or db is None:
            continue
        pairs = [m for m, n in matcher.knnMatch(da, db, k=2) if m.distance < 0.8 * n.distance]
        rotation = b.R @ a.R.T
        t = b.t - rotation @ a.t
        essential = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]]) @ rotation
        fundamental = np.linalg.inv(b.K).T @ essential @ np.linalg.inv(a.K)
        pa = np.c_[[np.add(ka[m.queryIdx].pt, 0.5) for m in pairs], np.ones(len(pairs))]  # OpenCV -> +0.5 centres
        pb = np.c_[[np.add(kb[m.trainIdx].pt, 0.5) for m in pairs], np.ones(len(pairs))]
        lines = pa @ fundamental.T
        distance = np.abs(np.sum(pb * lines, axis=1)) / np.hypot(lines[:, 0], lines[:, 1])
        matched += len(pairs)
        consistent += int(np.sum(distance < 2.0))
    assert consistent >= 200 and consistent > 0.5 * matched, (consistent, matched)
