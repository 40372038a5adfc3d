"""nerf backends: nerfstudio files (transforms.json writer, export reader), voxel voting, oracle cloud,
stereo pair geometry -- on data the tests make."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from roomflow.core.contracts.capture import CaptureManifest, FrameRecord
from roomflow.core.errors import BackendUnavailable, InputError
from roomflow.core.formats.cloud import open_cloud, xyz_of
from roomflow.core.geometry.equirect import equirect_rays
from roomflow.core.geometry.rig import RigParams, truth_camera_set
from roomflow.nerf.fusion import VoxelVotes
from roomflow.nerf.nerfstudio_backend import crop_box, read_export, run_nerfstudio, write_transforms
from roomflow.nerf.stereo import StereoParams, candidate_pairs, pair_depth, rectify_pair
from roomflow.core.stages import get_stage
from roomflow.testing.stages import run_stage

BOX = np.array([4.0, 3.0, 2.5])


def box_depth(width: int, centre: np.ndarray, world_from_pano: np.ndarray) -> np.ndarray:
    """Distance along each equirect ray from centre to the inside of the box [0, BOX]."""
    rays = equirect_rays(width, width // 2) @ world_from_pano.T
    with np.errstate(divide="ignore"):
        hits = np.where(rays > 0, (BOX - centre) / rays, -centre / rays)
    return np.min(np.where(np.isfinite(hits) & (hits > 0), hits, np.inf), axis=-1).astype(np.float32)


def box_capture(folder: Path, width: int = 512, frames: int = 3) -> CaptureManifest:
    """A synthetic capture of an empty box room with textured walls (truth depth and poses)."""
    palette = (np.random.default_rng(0).random((4096, 3)) * 255).astype(np.uint8)
    (folder / "frames").mkdir(parents=True)
    (folder / "truth" / "depth").mkdir(parents=True)
    records = []
    for index in range(frames):
        centre = np.array([1.5 + 0.3 * index, 1.5, 1.3])
        down, forward = np.array([0, 0, -1.0]), np.array([1.0, 0, 0])
        world_from_pano = np.column_stack([np.cross(down, forward), down, forward])
        depth = box_depth(width, centre, world_from_pano)
        hits = centre + depth[..., None] * (equirect_rays(width, width // 2) @ world_from_pano.T)
        cells = np.floor(hits / 0.03).astype(np.int64)  # a texture fixed on the walls: 3 cm cells
        image = palette[(cells[..., 0] * 73856093 ^ cells[..., 1] * 19349663 ^ cells[..., 2] * 83492791) % 4096]
        cv2.imwrite(str(folder / f"frames/frame_{index:04d}.jpg"), image)
        np.save(folder / f"truth/depth/frame_{index:04d}.npy", depth)
        records.append(FrameRecord(index=index * 5, image=f"frames/frame_{index:04d}.jpg", centre=tuple(centre),
                                   world_from_pano=world_from_pano.tolist(), depth=f"truth/depth/frame_{index:04d}.npy"))
    manifest = CaptureManifest(width=width, height=width // 2, frames=records, video=None, truth_scene=None)
    (folder / "capture.json").write_text(manifest.model_dump_json())
    return manifest


def test_transforms_json_uses_opengl_camera_to_world(tmp_path):
    cameras = truth_camera_set([(3, np.eye(3), np.array([1.0, 2.0, 1.5]))], RigParams(size_px=64))
    document = write_transforms(cameras, "images/", tmp_path / "transforms.json")
    assert json.loads((tmp_path / "transforms.json").read_text()) == document
    for frame, view in zip(document["frames"], cameras.views):
        c2w = np.asarray(frame["transform_matrix"])
        np.testing.assert_allclose(c2w[:3, 3], view.centre, atol=1e-12)
        np.testing.assert_allclose(-c2w[:3, 2], view.R[2], atol=1e-12)  # OpenGL looks down -z
        np.testing.assert_allclose(c2w[:3, 1], -view.R[1], atol=1e-12)  # and y is up
        assert frame["file_path"] == f"images/{view.image}" and frame["w"] == 64


def test_export_reader_inverts_the_dataparser_transform(tmp_path):
    import open3d as o3d

    rng = np.random.default_rng(1)
    world = rng.random((500, 3)) * BOX
    angle = 0.7
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    translation, scale = np.array([0.3, -1.2, 0.5]), 0.21
    exported = scale * (world @ rotation.T + translation)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(exported))
    cloud.colors = o3d.utility.Vector3dVector(np.full((500, 3), 0.5))
    o3d.io.write_point_cloud(str(tmp_path / "point_cloud.ply"), cloud)
    (tmp_path / "dataparser_transforms.json").write_text(json.dumps(
        {"transform": np.hstack([rotation, translation[:, None]]).tolist(), "scale": scale}))
    points, colors = read_export(tmp_path / "point_cloud.ply", tmp_path / "dataparser_transforms.json")
    np.testing.assert_allclose(points, world, atol=1e-5)
    assert colors.dtype == np.uint8 and np.all(colors == 128)
    assert crop_box(points, np.zeros(3), BOX / 2, 0.0).sum() == np.all(world <= BOX / 2, axis=1).sum()


def test_nerfstudio_without_ns_train_names_the_fallback(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    cameras = truth_camera_set([(0, np.eye(3), np.zeros(3))], RigParams(size_px=32))
    with pytest.raises(BackendUnavailable) as raised:
        run_nerfstudio(cameras, tmp_path, tmp_path / "work", get_stage("nerf").params_model().nerfstudio)
    assert "--backend nerf=stereo" in str(raised.value)


def test_voxel_votes_keep_surfaces_seen_twice_and_drop_single_map_floaters():
    rng = np.random.default_rng(2)
    wall = np.column_stack([rng.random(4000) * 2, rng.random(4000) * 2, np.full(4000, 1.005)])
    votes = VoxelVotes(0.01, reduce_every=5000)
    for _ in range(3):
        floaters = rng.random((50, 3)) * 2 + np.array([0, 0, 2])
        votes.add_map(np.concatenate([wall, floaters]), np.full((4050, 3), 200, np.uint8))
    xyz, rgb, maps = votes.result(min_maps=2)
    assert np.all(xyz[:, 2] < 1.01) and len(xyz) > 0.9 * len(np.unique(np.floor(wall / 0.01), axis=0))
    assert np.all(rgb == 200) and np.all(maps == 3)


def test_oracle_cloud_matches_truth_and_adds_the_requested_noise(tmp_path):
    box_capture(tmp_path / "cap")
    cameras = truth_camera_set([(0, np.eye(3), np.ones(3))], RigParams(size_px=32))
    (tmp_path / "cameras.json").write_text(cameras.model_dump_json())
    inputs = {"cameras": tmp_path / "cameras.json", "capture": tmp_path / "cap"}
    clean = run_stage("nerf", inputs, tmp_path / "w1", backend="oracle", oracle={"pixel_stride": 4})
    report = json.loads(clean["report"].read_text())
    assert report["truth"]["raw"]["median_m"] < 1e-3  # frame 0 only, exact depth
    noisy = run_stage("nerf", inputs, tmp_path / "w2", backend="oracle",
                      oracle={"pixel_stride": 4, "noise_m": 0.02, "floater_share": 0.1})
    noisy_truth = json.loads(noisy["report"].read_text())["truth"]["raw"]
    assert 0.005 < noisy_truth["median_m"] < 0.03 and 0.08 < 1 - noisy_truth["within_5cm"] < 0.2
    xyz = xyz_of(open_cloud(noisy["cloud"]))
    assert np.all(xyz > -0.2) and np.all(xyz < BOX + 0.2)
    with pytest.raises(InputError, match="needs the synthetic capture"):
        run_stage("nerf", {"cameras": tmp_path / "cameras.json"}, tmp_path / "w3", backend="oracle")


def test_stereo_pair_on_truth_cameras_measures_depth_and_rejects_wrong_poses(tmp_path):
    manifest = box_capture(tmp_path / "cap", width=1024)
    rig = RigParams(size_px=256)
    out = run_stage("sfm", {"frames": _frames(tmp_path, manifest), "capture": tmp_path / "cap"}, tmp_path / "sfm",
                    backend="oracle", rig=rig.model_dump())
    from roomflow.nerf.stage import load_cameras

    cameras = load_cameras(out["cameras"])
    sparse = xyz_of(open_cloud(out["sparse"])).astype(float)
    params = StereoParams()
    pairs = candidate_pairs(cameras, params)
    assert pairs and all(a.frame_index < b.frame_index for a, b in pairs)
    left, right = pairs[0]
    result = pair_depth(left, right, out["views"], sparse, params)
    assert result is not None and result.agree_share > 0.9 and result.median_error < 0.01
    # a pose wrong by 10 cm sideways: the sparse check must see it
    shifted = right.model_copy(update={"translation": tuple(right.t + right.R @ np.array([0.0, 0.0, 0.0]) +
                                                           np.array([0.1, 0.0, 0.0]))})
    wrong = pair_depth(left, shifted, out["views"], sparse, params)
    assert wrong is None or wrong.agree_share < params.min_agree_share
    image = cv2.imread(str(out["views"] / left.image))
    rect_l, rect_r, K, rect = rectify_pair(left, right, image, image)
    assert rect_l.shape == image.shape and np.allclose(rect @ rect.T, np.eye(3))


def _frames(tmp_path: Path, manifest: CaptureManifest) -> Path:
    out = run_stage("ingest", {"capture": tmp_path / "cap"}, tmp_path / "ingest")
    return out["frames"]


def test_views_recut_larger_match_sfm_views_cut_at_that_size(tmp_path):
    """SfM poses small views; nerf view_size_px re-cuts them larger from the frames: the same cameras and
    pixels as sfm cutting at that size directly (intrinsics scaled, poses kept), and the stage uses them."""
    from roomflow.nerf.recut import recut_views
    from roomflow.nerf.stage import load_cameras

    manifest = box_capture(tmp_path / "cap", width=1024)
    frames = _frames(tmp_path, manifest)
    small = run_stage("sfm", {"frames": frames, "capture": tmp_path / "cap"}, tmp_path / "s1", backend="oracle",
                      rig={"size_px": 96})
    large = run_stage("sfm", {"frames": frames, "capture": tmp_path / "cap"}, tmp_path / "s2", backend="oracle",
                      rig={"size_px": 288})
    recut = recut_views(load_cameras(small["cameras"]), frames, 288, tmp_path / "recut")
    expected = {v.name: v for v in load_cameras(large["cameras"]).views}
    assert len(recut.views) == len(expected) == 3 * 8
    for view in recut.views:
        truth = expected[view.name]
        assert (view.width, view.height) == (288, 288) and np.allclose(view.K, truth.K)
        assert np.allclose(view.R, truth.R) and np.allclose(view.t, truth.t)
    for name in list(expected)[:4]:
        ours = cv2.imread(str(tmp_path / "recut" / expected[name].image)).astype(float)
        theirs = cv2.imread(str(large["views"] / expected[name].image)).astype(float)
        assert np.abs(ours - theirs).mean() < 2.0
    inputs = {"cameras": small["cameras"], "views": small["views"], "sparse": small["sparse"]}
    with pytest.raises(InputError, match="needs input `frames`"):
        run_stage("nerf", inputs, tmp_path / "n0", view_size_px=288)
    dense = run_stage("nerf", {**inputs, "frames": frames}, tmp_path / "n1", view_size_px=288,
                      stereo={"min_checks": 3})
    report = json.loads(dense["report"].read_text())
    assert report["view_size_px"] == 288 and report["stereo"]["accepted"] >= 1


def test_dense_views_are_never_cut_finer_than_the_frames_hold(tmp_path):
    """A 1024 px equirect holds 1024 / 2 pi px per radian: a 100 deg view of more than ~390 px only
    interpolates. view_size_px above that is capped there (and never below SfM's own views)."""
    from roomflow.nerf.recut import native_size_px
    from roomflow.nerf.stage import load_cameras

    manifest = box_capture(tmp_path / "cap", width=1024)
    frames = _frames(tmp_path, manifest)
    small = run_stage("sfm", {"frames": frames, "capture": tmp_path / "cap"}, tmp_path / "s1", backend="oracle",
                      rig={"size_px": 96})
    cameras = load_cameras(small["cameras"])
    native = native_size_px(cameras, 1024)
    view = cameras.views[0]
    assert 380 <= native <= 395 and native * view.fx / view.width == pytest.approx(1024 / (2 * np.pi), rel=0.01)
    inputs = {"cameras": small["cameras"], "views": small["views"], "sparse": small["sparse"], "frames": frames}
    dense = run_stage("nerf", inputs, tmp_path / "n1", view_size_px=1024, stereo={"min_checks": 3})
    assert json.loads(dense["report"].read_text())["view_size_px"] == native


def _plane_depth(view, height: float) -> np.ndarray:
    """Depth (z, m) of the floor plane z = height seen by a CameraView (0 where it is not in front)."""
    rows, cols = np.mgrid[0:view.height, 0:view.width]
    camera = np.stack([(cols + 0.5 - view.cx) / view.fx, (rows + 0.5 - view.cy) / view.fy, np.ones(rows.shape)], -1)
    rays = camera @ view.R  # world directions per unit camera z
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (height - view.centre[2]) / rays[..., 2]
    return np.where(np.isfinite(z) & (z > 0), z, 0).astype(np.float32)


def test_geometric_consistency_rejects_a_depth_only_its_own_pair_supports():
    """Four views looking down at a floor; view 0's depth is wrong (+8 cm) in a patch and view 1 (the
    other view of its pair) repeats the error. The check runs against views of other pairs only:
    they support the true floor and none supports the patch; counting the pair's own view would."""
    from roomflow.nerf.multiview import (MultiviewParams, VirtualDepth, consistency_neighbours, geometric_support,
                                         rectified_rotations, reference_points, virtual_view)

    K = np.array([[80.0, 0, 64], [0, 80.0, 64], [0, 0, 1]])
    centres = [np.array([0.0, 0, 1.4]), np.array([0.6, 0, 1.4]), np.array([0, 0.6, 1.4]), np.array([0.6, 0.6, 1.5])]
    rotation = rectified_rotations(centres[0], centres[1], (90.0,))[0]  # straight down
    views = [virtual_view(f"v{i}", rotation, c, K, 128, i) for i, c in enumerate(centres)]
    depths = [_plane_depth(v, 0.0) for v in views]
    patch = (slice(50, 62), slice(66, 78))
    depths[0][patch] += 0.08
    wrong = np.zeros_like(depths[0])
    wrong[patch] = depths[0][patch]
    world, _ = reference_points(views[0], wrong, np.zeros((128, 128, 3), np.uint8), 1)
    camera = world @ views[1].R.T + views[1].t  # view 1 sees the same wrong surface (z-buffered)
    u = np.floor(camera[:, 0] / camera[:, 2] * 80 + 64).astype(int)
    v = np.floor(camera[:, 1] / camera[:, 2] * 80 + 64).astype(int)
    inside = (u >= 0) & (v >= 0) & (u < 128) & (v < 128)
    depths[1][v[inside], u[inside]] = camera[inside, 2]
    params = MultiviewParams(reprojection_px=1.5, depth_tolerance_m=0.01, depth_tolerance_rel=0.002)
    # views 0 and 1 are one pair's; the check uses only views of other pairs
    items = [VirtualDepth(view, depth, np.zeros((128, 128, 3), np.uint8), pair)
             for view, depth, pair in zip(views, depths, [(0, 1), (0, 1), (2, 4), (3, 5)])]
    grid = np.stack(np.meshgrid(np.linspace(-0.3, 0.9, 13), np.linspace(-0.3, 0.9, 13), [0.0]), -1).reshape(-1, 3)
    checks = consistency_neighbours(items, grid, 8, 5)
    assert sorted(checks[0]) == [2, 3]
    support, checked, depth, _ = geometric_support(views[0], depths[0], [(views[k], depths[k]) for k in checks[0]], params)
    floor = (slice(30, 40), slice(70, 80))
    assert (support[floor] == 2).all() and np.allclose(depth[floor], 1.4, atol=2e-3)
    assert (checked[patch] == 2).all() and (support[patch] == 0).all()
    # counting the pair's own other view (what a filter of two views does) keeps most of the patch
    own, _, _, _ = geometric_support(views[0], depths[0], [(views[k], depths[k]) for k in (1, 2, 3)], params)
    assert (own[patch] >= 1).mean() > 0.8 and (own[patch] <= 1).all()


def test_rectified_views_of_a_pair_look_around_the_baseline_and_use_the_whole_view(tmp_path):
    """Rectified rotations: x along the baseline, rolls 45/135 look 45 degrees down; a pair cut from
    two 360 frames gets depth across the whole view, its first numDisparities columns included
    (the cuts are widened leftwards; an unwidened SGBM leaves them empty)."""
    from roomflow.nerf.multiview import MultiviewParams, frame_pairs, frame_poses, pair_views, read_frames
    from roomflow.nerf.stage import load_cameras

    left, right = np.array([1.0, 1.0, 1.3]), np.array([1.5, 1.2, 1.3])
    from roomflow.nerf.multiview import rectified_rotations

    for rotation, roll in zip(rectified_rotations(left, right, (45.0, 135.0, 225.0)), (45, 135, 225)):
        assert np.allclose(rotation @ rotation.T, np.eye(3)) and np.linalg.det(rotation) > 0
        assert np.allclose(rotation[0], (right - left) / np.linalg.norm(right - left))
        assert rotation[2][2] == pytest.approx(-np.sin(np.deg2rad(roll)), abs=1e-9)
    manifest = box_capture(tmp_path / "cap", width=1024, frames=2)
    frames = _frames(tmp_path, manifest)
    sfm = run_stage("sfm", {"frames": frames, "capture": tmp_path / "cap"}, tmp_path / "s", backend="oracle",
                    rig={"size_px": 256})
    cameras = load_cameras(sfm["cameras"])
    sparse = xyz_of(open_cloud(sfm["sparse"])).astype(float)
    poses = frame_poses(cameras)
    stereo, params = StereoParams(min_checks=3), MultiviewParams(roll_deg=(90.0,))
    pairs = frame_pairs(poses, stereo, params)
    assert pairs == [(0, 5)]
    accepted, rejected, unjudged = pair_views(read_frames(frames, {0, 5}), poses, pairs[0], sparse, stereo,
                                              params, 256)
    assert len(accepted) == 1 and accepted[0].depth.shape == (256, 256)
    depth = accepted[0].depth
    assert (depth[:, :64] > 0).mean() > 0.5  # the left quarter: inside the disparity range
    truth = _plane_depth(accepted[0].view, 0.0)  # looking straight down at the floor z = 0
    good = (depth > 0) & (truth > 0)
    assert good.mean() > 0.9 and np.median(np.abs(depth[good] - truth[good]) / truth[good]) < 0.012
    # matched against the right view warped by the floor's own plane (z = 0): a small residual search
    # finds the floor everywhere (a warp of the wrong sign or scale leaves it outside the search)
    from roomflow.nerf.multiview import plane_depth

    images = read_frames(frames, {0, 5})
    plane = plane_depth(images, poses, pairs[0], np.asarray(accepted[0].view.rotation), accepted[0].view.K, 256, 0.0,
                        stereo, 32)
    on_floor = (plane > 0) & (truth > 0)
    assert on_floor.mean() > 0.8 and np.median(np.abs(plane[on_floor] - truth[on_floor]) / truth[on_floor]) < 0.012
    assert plane_depth(images, poses, pairs[0], np.asarray(accepted[0].view.rotation), accepted[0].view.K, 256, 1.25,
                       stereo, 32) is None  # a plane at eye height is not seen


def test_multiview_sees_more_of_the_room_than_pairs_along_the_walk(tmp_path):
    """Oracle poses of a textured box: every view against its neighbours (not only the next frames')
    gives more points than the stereo backend at the same accuracy."""
    manifest = box_capture(tmp_path / "cap", width=768, frames=4)
    frames = _frames(tmp_path, manifest)
    sfm = run_stage("sfm", {"frames": frames, "capture": tmp_path / "cap"}, tmp_path / "s",
                    backend="oracle", rig={"size_px": 192})
    inputs = {"cameras": sfm["cameras"], "views": sfm["views"], "sparse": sfm["sparse"], "capture": tmp_path / "cap"}
    with pytest.raises(InputError, match="needs input `frames`"):
        run_stage("nerf", inputs, tmp_path / "no-frames", backend="multiview")
    inputs["frames"] = frames
    reports = {}
    for backend in ("stereo", "multiview"):
        out = run_stage("nerf", inputs, tmp_path / backend, backend=backend, stereo={"min_checks": 3})
        reports[backend] = json.loads(out["report"].read_text())
    stereo, multiview = reports["stereo"], reports["multiview"]
    assert multiview["multiview"]["references"] >= 4 and multiview["multiview"]["mean_confidence"] > 0.6
    assert multiview["points"] > 1.5 * stereo["points"]
    assert multiview["truth"]["raw"]["within_5cm"] >= stereo["truth"]["raw"]["within_5cm"] - 0.01
    assert multiview["truth"]["raw"]["within_2cm"] >= stereo["truth"]["raw"]["within_2cm"] - 0.03
