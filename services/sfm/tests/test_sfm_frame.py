"""Levelling, similarity fit, marker corners and triangulation on synthetic data with known truth."""

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from roomflow.core.geometry.rig import RigParams, truth_camera_set
from roomflow.sfm.levelling import level
from roomflow.sfm.markers import marker_scales, refine_corners, triangulate
from roomflow.core.geometry.camera_truth import umeyama
from roomflow.core.geometry.similarity import transform_cameras, transform_points


def box_room_points(rng, size=(5.0, 4.0, 2.8), count=6000):
    """Points on the 6 faces of a room box [0,Lx]x[0,Ly]x[0,H] plus a table top, room frame."""
    lx, ly, h = size
    faces = rng.integers(0, 7, count)
    points = rng.random((count, 3)) * size
    for face, (axis, value) in enumerate([(2, 0.0), (2, h), (0, 0.0), (0, lx), (1, 0.0), (1, ly)]):
        points[faces == face, axis] = value
    table = faces == 6
    points[table] = np.column_stack([1 + rng.random(table.sum()), 1 + rng.random(table.sum()),
                                     np.full(table.sum(), 0.75)])
    return points + rng.normal(scale=0.003, size=points.shape)


def upright_frames(rng, count=4):
    poses = []
    for index in range(count):
        yaw = 0.3 + 0.2 * index
        forward = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        down = np.array([0.0, 0.0, -1.0])
        world_from_pano = np.column_stack([np.cross(down, forward), down, forward])
        poses.append((index, world_from_pano, np.array([1.5 + 0.5 * index, 2.0, 1.4])))
    return poses


def random_similarity(rng, scale):
    transform = np.eye(4)
    transform[:3, :3] = scale * Rotation.random(random_state=rng.integers(1 << 30)).as_matrix()
    transform[:3, 3] = rng.normal(size=3) * 3
    return transform


def test_umeyama_recovers_a_similarity():
    rng = np.random.default_rng(0)
    source = rng.normal(size=(20, 3))
    transform = random_similarity(rng, 0.37)
    scale, rotation, translation = umeyama(source, transform_points(source, transform))
    assert scale == pytest.approx(0.37, rel=1e-9)
    np.testing.assert_allclose(scale * rotation, transform[:3, :3], atol=1e-9)
    np.testing.assert_allclose(translation, transform[:3, 3], atol=1e-9)


def test_levelling_undoes_an_unknown_similarity():
    rng = np.random.default_rng(1)
    room_points = box_room_points(rng)
    truth_cameras = truth_camera_set(upright_frames(rng), RigParams(size_px=64))
    sfm_from_room = random_similarity(rng, 4.2)
    sfm_points = transform_points(room_points, sfm_from_room)
    sfm_cameras = transform_cameras(truth_cameras, sfm_from_room, frame="sfm")
    levelling = level(sfm_points, sfm_cameras)
    assert levelling.height == pytest.approx(2.8 * 4.2, rel=2e-3)  # sfm units = 4.2 x metres
    room_from_sfm = levelling.room_from_sfm(1 / 4.2)
    recovered = transform_points(sfm_points, room_from_sfm)
    assert np.median(np.abs(recovered - room_points)) < 0.01
    centres = np.array([v.centre for v in transform_cameras(sfm_cameras, room_from_sfm).views])
    np.testing.assert_allclose(centres, [v.centre for v in truth_cameras.views], atol=0.02)


def test_the_floor_is_the_lowest_wide_plane_not_the_best_supported_one():
    """A room full of chairs: SfM sees 7x more seat points (0.45 m) than floor points. The old rule
    (lowest plane with >= 20 % of the best one's inliers) put the floor on the seats: the room frame
    sat 0.45 m up and the height came out 2.45 m."""
    rng = np.random.default_rng(4)
    lx, ly, h = 6.0, 6.3, 2.9
    walls = box_room_points(rng, (lx, ly, h), 3000)
    walls = walls[(np.abs(walls[:, 2]) > 0.01) & (np.abs(walls[:, 2] - h) > 0.01)]  # walls and the table only
    def plane(count, z):
        return np.column_stack([rng.random(count) * lx, rng.random(count) * ly, np.full(count, z)])
    seats = np.concatenate([np.column_stack([x + rng.random(25) * 0.4, y + rng.random(25) * 0.4, np.full(25, 0.45)])
                            for x in np.arange(0.5, 5.5, 1.0) for y in np.arange(0.5, 5.5, 1.5)])
    points = np.concatenate([walls, plane(60, 0.0), seats, plane(400, h)])
    points += rng.normal(scale=0.003, size=points.shape)
    cameras = truth_camera_set(upright_frames(rng), RigParams(size_px=400))
    levelling = level(points, cameras)
    assert levelling.floor == pytest.approx(0.0, abs=0.02)
    assert levelling.height == pytest.approx(h, rel=0.01)


def test_refined_corners_of_a_blurred_marker_are_unbiased():
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    big = np.full((800, 800), 255, np.uint8)
    big[200:600, 200:600] = cv2.aruco.generateImageMarker(dictionary, 7, 400)
    image = cv2.resize(cv2.GaussianBlur(big, (0, 0), 8), (80, 80), interpolation=cv2.INTER_AREA)
    truth = np.array([[20, 20], [60, 20], [60, 60], [20, 60]], float) - 0.5  # OpenCV pixel centres
    detector = cv2.aruco.ArucoDetector(dictionary, cv2.aruco.DetectorParameters())
    corners, ids, _ = detector.detectMarkers(image)
    assert ids is not None and ids.ravel().tolist() == [7]
    detected = corners[0].reshape(4, 2).astype(float)
    refined = refine_corners(image, detected)
    assert np.abs(refined - truth).max() < 0.1
    edge = np.linalg.norm(refined - np.roll(refined, -1, axis=0), axis=1).mean()
    assert edge == pytest.approx(40.0, rel=0.005)


@pytest.mark.parametrize("marker_id", [3, 7, 11, 19])
def test_refined_edge_of_a_small_marker_is_not_lifted_by_its_bits(marker_id):
    """A 21 px marker (a 0.2 m marker 3 m from a 480 px view) blurred by 0.75 px: its black border is
    3.5 px wide, so a fixed 3 px profile read the white bits behind it as 'dark', and the edges came out
    0.4-0.7 % long (the room 0.6 % small). The levels are now read within half a border module."""
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    supersample = 10
    big = np.full((60 * supersample, 60 * supersample), 255, np.uint8)
    big[200:410, 200:410] = cv2.aruco.generateImageMarker(dictionary, marker_id, 21 * supersample)
    image = cv2.resize(cv2.GaussianBlur(big, (0, 0), 0.75 * supersample), (60, 60), interpolation=cv2.INTER_AREA)
    corners, ids, _ = cv2.aruco.ArucoDetector(dictionary, cv2.aruco.DetectorParameters()).detectMarkers(image)
    assert ids is not None and ids.ravel().tolist() == [marker_id]
    refined = refine_corners(image, corners[0].reshape(4, 2).astype(float))
    edge = np.linalg.norm(refined - np.roll(refined, -1, axis=0), axis=1).mean()
    assert edge == pytest.approx(21.0, rel=0.003)


def test_marker_triangulation_gives_the_scale():
    rng = np.random.default_rng(3)
    cameras = truth_camera_set(upright_frames(rng), RigParams(size_px=400))
    corners = np.array([[0.0, 1.9, 1.6], [0.0, 2.1, 1.6], [0.0, 2.1, 1.4], [0.0, 1.9, 1.4]])  # on wall x = 0
    scaled = transform_cameras(cameras, np.diag([2.5, 2.5, 2.5, 1.0]), frame="sfm")  # sfm units = 2.5 x m
    observations = []
    for view in scaled.views:
        uv, depth = view.project(corners * 2.5)
        if np.all(depth > 0) and np.all((uv > 0) & (uv < 400)):
            observations.append((view.name, uv + rng.normal(scale=0.05, size=uv.shape)))
    assert len({name.split("_")[0] for name, _ in observations}) >= 2
    (result,) = marker_scales(scaled, {5: observations}, {5: 0.2})
    assert result.scale == pytest.approx(1 / 2.5, rel=0.005)
    np.testing.assert_allclose(result.corners / 2.5, corners, atol=0.03)
    exact = [(name, scaled.view(name).project(corners * 2.5)[0]) for name, _ in observations]
    views = [scaled.view(name) for name, _ in exact]
    P = [v.K @ np.hstack([v.R, v.t[:, None]]) for v in views]
    np.testing.assert_allclose(triangulate(P, [uv[0] for _, uv in exact]), corners[0] * 2.5, atol=1e-6)


@pytest.mark.parametrize("marker_scale, warned", [(1.0, False), (1.16, True)])
def test_a_marker_scale_that_disagrees_with_the_room_height_is_warned(monkeypatch, caplog, tmp_path,
                                                                         marker_scale, warned):
    """The room is 2.8 m high in the points and 2.8 m as given; markers saying otherwise by 16 % mean the
    levelling stood on another level (classroom-chairs: the seats) or the height given is wrong."""
    import logging

    import roomflow.sfm.scaling as scaling
    from roomflow.sfm.markers import MarkerScale

    rng = np.random.default_rng(1)
    points = box_room_points(rng)
    cameras = truth_camera_set(upright_frames(rng), RigParams(size_px=400))
    fake = [MarkerScale(i, np.zeros((4, 3)), 0.2, marker_scale, 3) for i in range(3)]
    monkeypatch.setattr(scaling, "detect", lambda *args: {})
    monkeypatch.setattr(scaling, "marker_scales", lambda *args: fake)
    capture = scaling.CaptureManifest(width=64, height=32, frames=[], room_height_m=2.8,
                                      markers=[{"id": i, "size_m": 0.2, "corners": [[0, 0, 0]] * 4} for i in range(3)])
    log = logging.getLogger("roomflow.sfm.test")
    with caplog.at_level(logging.WARNING, logger="roomflow.sfm.test"):
        _, _, report = scaling.metric_frame(cameras, points, tmp_path, capture, scaling.ScaleParams(), log)
    assert report["scale_disagreement"] == pytest.approx(abs(marker_scale - 1), abs=0.01)
    assert ("disagree by 16%" in caplog.text) is warned


def seats_over_a_hidden_floor(rng, lx=6.0, ly=6.3, h=2.9, outliers=0, seat_rise=0.0):
    """A room of chairs whose floor SfM barely saw: 20 floor points (too few for a plane), 500 on the
    seats at 0.45 m (rising ``seat_rise`` m per m of y: chairs of slightly different heights), legs
    between, walls and a ceiling, and ``outliers`` far triangulations 0.5-1.5 m under the floor or over
    the ceiling; room frame."""
    walls = box_room_points(rng, (lx, ly, h), 3000)
    walls = walls[(walls[:, 2] > 0.6) & (np.abs(walls[:, 2] - h) > 0.01)]  # furniture hides the lower walls
    def plane(count, z):
        return np.column_stack([rng.random(count) * lx, rng.random(count) * ly, np.full(count, z)])
    seats = np.concatenate([np.column_stack([x + rng.random(25) * 0.4, y + rng.random(25) * 0.4,
                                             np.full(25, 0.45 + seat_rise * y)])
                            for x in np.arange(0.5, 5.5, 1.0) for y in np.arange(0.5, 5.5, 1.5)])
    legs = np.column_stack([rng.random(60) * lx, rng.random(60) * ly, 0.1 + rng.random(60) * 0.3])
    below, beyond = rng.random(outliers) < 0.5, 0.5 + rng.random(outliers)
    stray = np.column_stack([rng.random(outliers) * lx, rng.random(outliers) * ly,
                             np.where(below, -beyond, h + beyond)])
    points = np.concatenate([walls, plane(20, 0.0), seats, legs, plane(400, h), stray])
    return points + rng.normal(scale=0.003, size=points.shape)


@pytest.mark.parametrize("given_height, floor, outliers, seat_rise",
                         [(2.9, 0.0, 0, 0.0), (2.9, 0.0, 90, 0.0), (2.9, 0.0, 0, 0.012), (3.3, 0.45, 0, 0.0)])
def test_a_floor_on_the_seats_moves_to_the_span_of_the_given_height(monkeypatch, tmp_path, given_height, floor,
                                                                    outliers, seat_rise):
    """Without a floor plane the lowest wide plane is the seats (floor 0.45 m up, 2.45 m high); markers
    say the room is as high as given, so the floor moves down to the span holding the legs and floor
    points, also when SfM's far outliers (3 % here; classroom-chairs at 3072 px: 65 of 4836) stay out of
    every span, and level on the ceiling when the seats rise across the room (the seat plane tilted the
    frame). A given height the points do not bear out (3.3 m) moves nothing."""
    import logging

    import roomflow.sfm.scaling as scaling
    from roomflow.sfm.markers import MarkerScale

    rng = np.random.default_rng(6)
    points = seats_over_a_hidden_floor(rng, outliers=outliers, seat_rise=seat_rise)
    cameras = truth_camera_set(upright_frames(rng), RigParams(size_px=400))
    assert level(points, cameras).floor == pytest.approx(0.45, abs=0.02)
    monkeypatch.setattr(scaling, "detect", lambda *args: {})
    monkeypatch.setattr(scaling, "marker_scales", lambda *args: [MarkerScale(i, np.zeros((4, 3)), 0.2, 1.0, 3)
                                                                 for i in range(3)])
    capture = scaling.CaptureManifest(width=64, height=32, frames=[], room_height_m=given_height,
                                      markers=[{"id": i, "size_m": 0.2, "corners": [[0, 0, 0]] * 4} for i in range(3)])
    _, room_points, report = scaling.metric_frame(cameras, points, tmp_path, capture, scaling.ScaleParams(),
                                                  logging.getLogger("roomflow.sfm.test"))
    ceiling = room_points[len(room_points) - outliers - 400:len(room_points) - outliers]
    ceiling_z = float(np.median(ceiling[:, 2]))
    if floor == 0.0:
        assert report["floor_moved_m"] == pytest.approx(-0.45, abs=0.02)
        assert ceiling_z == pytest.approx(2.9, abs=0.02)
        assert np.ptp(np.percentile(ceiling[:, 2], [5, 95])) < 0.015  # level: not tilted with the seats
    else:
        assert "floor_moved_m" not in report
        assert ceiling_z == pytest.approx(2.9 - 0.45, abs=0.02)
