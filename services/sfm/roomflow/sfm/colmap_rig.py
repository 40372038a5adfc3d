"""Camera poses of rig views with pycolmap 4.2 (rig config: the views of one frame share one centre).

COLMAP work folder layout: images/v{k}/frame_{index:06d}.jpg (view k of every frame in folder k, so
``CameraMode.PER_FOLDER`` gives one camera per view and the rig config groups images by file name
into frames), masks/<image name>.png (each panorama pixel is assigned to one view only, as in
pycolmap.panorama, so overlapping views do not duplicate features).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
from pydantic import Field

from roomflow.core.contracts.cameras import CameraSet, CameraView
from roomflow.core.errors import InputError
from roomflow.core.geometry.rig import RigParams, view_name, write_rig_views
from roomflow.core.params import StageParams
from roomflow.sfm.prematch import PrematchParams, frame_features, prematch_pairs

log = logging.getLogger("roomflow.sfm.colmap")


class ColmapParams(StageParams):
    max_features: int = Field(default=8192, ge=256, description="SIFT features per view")
    pairing: Literal["auto", "prematch", "same_view", "sequential"] = Field(default="auto", description=(
        "prematch: the view pairs that share features in a cheap pre-match of whole frames (prematch.py; "
        "finds lanes walked the other way); same_view: view k with views k, k+-1 of the next "
        "sequential_overlap frames; sequential: COLMAP sequential matching, every view pair of those frames; "
        "auto: prematch and same_view together below global_from_frames frames (the along-walk pairs give the "
        "dense sparse cloud the stereo stage checks its pairs against: prematch alone gave the demo 2.3 k sparse "
        "points and lost its tables and vents), prematch alone from there on (matching every same_view pair of "
        "a 96-frame capture costs ~13x the prematch pairs)"))
    prematch: PrematchParams = Field(default_factory=PrematchParams)
    sequential_overlap: int = Field(default=10, ge=1, description="frames matched with each frame (same_view, sequential)")
    quadratic_overlap: bool = Field(default=True, description="also match frames 2^k apart (same_view, sequential)")
    mapper: Literal["auto", "incremental", "global"] = Field(default="auto", description=(
        "incremental: COLMAP's incremental mapper (frames registered one by one); global: GLOMAP "
        "(pycolmap.global_mapping: rotation averaging + global positioning, much faster on many frames); "
        "auto: global from global_from_frames frames on"))
    global_from_frames: int = Field(default=48, ge=2, description="mapper auto: frames from which mapping is global")
    first_octave: int = Field(default=-1, ge=-1, le=2, description=(
        "SIFT's first octave: -1 doubles the view first (COLMAP's default, most features), 0 does not (~4x faster)"))
    min_features: int = Field(default=80, ge=0, description="median SIFT features per view below which frames are textureless")
    num_threads: int = Field(default=-1, description="-1 = all cores")
    seed: int = 0


@dataclass
class ColmapResult:
    cameras: CameraSet  # frame "sfm"
    points: np.ndarray  # (N,3) float64, sfm frame
    colors: np.ndarray  # (N,3) uint8 RGB
    errors: np.ndarray  # (N,) reprojection error per point, px
    total_views: int
    mean_reprojection_px: float
    median_features: float


def colmap_image_name(frame_index: int, view_index: int) -> str:
    return f"v{view_index}/frame_{frame_index:06d}.jpg"


def parse_image_name(name: str) -> tuple[int, int]:
    """(frame index, view index) of a colmap_image_name."""
    folder, file_name = name.split("/", 1)
    return int(Path(file_name).stem.split("_")[1]), int(folder[1:])


def view_masks(rig: RigParams) -> list[np.ndarray]:
    """uint8 mask per view: 255 where this view's axis is the closest to the pixel's ray (pycolmap.panorama)."""
    rotations = rig.rotations()
    axes = np.stack([R[2] for R in rotations])  # each view's optical axis, panorama frame
    K_inv = np.linalg.inv(rig.intrinsics())
    u, v = np.meshgrid(np.arange(rig.size_px) + 0.5, np.arange(rig.size_px) + 0.5)
    pixels = np.stack([u, v, np.ones_like(u)], axis=-1) @ K_inv.T
    masks = []
    for index, R in enumerate(rotations):
        rays = pixels @ R  # panorama-frame rays
        masks.append(((np.argmax(rays @ axes.T, axis=-1) == index) * 255).astype(np.uint8))
    return masks


def write_views(frames: list[tuple[int, Path]], rig: RigParams, views_dir: Path, colmap_dir: Path,
                track=lambda items, **_: items, quality: int = 95) -> None:
    """Cut each equirect frame into the rig's views: views_dir/<view name>.jpg (the artifact, by the
    core's rig cutter) and hard links colmap_dir/images/v{k}/frame_*.jpg, plus the view masks."""
    masks = view_masks(rig)
    for frame_index, view_index, target in write_rig_views(frames, rig, views_dir, quality, track):
        link = colmap_dir / "images" / colmap_image_name(frame_index, view_index)
        link.parent.mkdir(parents=True, exist_ok=True)
        try:
            link.hardlink_to(target)
        except OSError:
            link.write_bytes(target.read_bytes())
        mask_path = colmap_dir / "masks" / (colmap_image_name(frame_index, view_index) + ".png")
        mask_path.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(mask_path), masks[view_index])


def matches_along_walk(params: ColmapParams, frames: int) -> bool:
    """Whether the same_view pairs (along the walk) are matched: pairing same_view, or auto on a capture of fewer
    than ``global_from_frames`` frames (beside the prematch pairs: the stereo stage checks its pairs against the
    sparse points those along-walk matches give)."""
    return params.pairing == "same_view" or (params.pairing == "auto" and frames < params.global_from_frames)


def merged_pairs(first: list[tuple[str, str]], more: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """``first`` then the pairs of ``more`` not in it (in either order)."""
    known = {tuple(sorted(pair)) for pair in first}
    return list(first) + [pair for pair in more if tuple(sorted(pair)) not in known]


def view_pairs(frame_indices: list[int], rig: RigParams, overlap: int, quadratic: bool) -> list[tuple[str, str]]:
    """Image pairs: view k of frame i with views k, k-1 and k+1 (same ring) of frames i+1..i+overlap
    (and i+2^m with ``quadratic``), as COLMAP image names."""
    frames = sorted(frame_indices)
    per_ring = rig.views_per_ring
    rings = len(rig.ring_pitches_deg)
    steps = set(range(1, overlap + 1))
    if quadratic:
        steps |= {2 ** m for m in range(int(np.log2(max(len(frames), 1))) + 1)}
    pairs = []
    for position, frame in enumerate(frames):
        for step in sorted(steps):
            if position + step >= len(frames):
                continue
            other = frames[position + step]
            for ring in range(rings):
                for slot in range(per_ring):
                    view = ring * per_ring + slot
                    for delta in ((0,) if per_ring < 3 else (-1, 0, 1)):
                        partner = ring * per_ring + (slot + delta) % per_ring
                        pairs.append((colmap_image_name(frame, view), colmap_image_name(other, partner)))
    return pairs


def rig_config(rig: RigParams):
    """pycolmap RigConfig of the virtual views, view 0 the reference sensor (cf. create_pano_rig_config)."""
    import pycolmap

    rotations = rig.rotations()
    cameras = []
    for index, cam_from_pano in enumerate(rotations):
        cam_from_rig = None
        if index:
            cam_from_rig = pycolmap.Rigid3d(pycolmap.Rotation3d(cam_from_pano @ rotations[0].T), np.zeros((3, 1)))
        cameras.append(pycolmap.RigConfigCamera(ref_sensor=index == 0, image_prefix=f"v{index}/",
                                                cam_from_rig=cam_from_rig))
    return pycolmap.RigConfig(cameras=cameras)


def _count_rows(database: Path, table: str) -> int:
    """Rows of a COLMAP database table as far as its main file holds them (0 when unreadable).

    Opened ``immutable``: no lock and no mapping of the WAL's -shm file, which COLMAP truncates when it
    closes the database (a reader holding it mapped then dies of SIGBUS); rows still in the WAL are
    counted once COLMAP checkpoints them, so the count lags a little."""
    import sqlite3
    from contextlib import closing

    try:
        with closing(sqlite3.connect(f"file:{database}?mode=ro&immutable=1", uri=True, timeout=0.2)) as connection:
            return int(connection.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0])
    except sqlite3.Error:
        return 0


def watched(work: Callable[[], object], count: Callable[[], int], total: int | None, desc: str, track,
            interval_s: float = 1.0, fill: bool = True):
    """Run ``work`` (a pycolmap call: it releases the GIL) in a thread while the caller's ``track``
    (roomflow.core.progress.Progress.track: a bar on a terminal, progress events on the bus) advances
    by what ``count`` finds every ``interval_s`` (pycolmap 4.2 has no extraction/matching callback: the
    database's rows are the progress); ``fill``: the bar ends at ``total`` (else where the count got).
    Returns work's result; re-raises its exception."""
    import threading

    outcome: dict = {}

    def target() -> None:
        try:
            outcome["value"] = work()
        except BaseException as error:  # noqa: BLE001 - handed to the caller's thread
            outcome["error"] = error

    thread = threading.Thread(target=target, name=f"colmap-{desc}", daemon=True)
    thread.start()

    def ticks():
        seen = 0
        while thread.is_alive():
            thread.join(interval_s)
            now = min(count(), total) if total else count()
            for _ in range(max(0, now - seen)):
                yield None
            seen = max(seen, now)
        if total and fill:
            for _ in range(total - seen):
                yield None

    for _ in track(ticks(), total=total, desc=desc):
        pass
    thread.join()
    if "error" in outcome:
        raise outcome["error"]
    return outcome.get("value")


def run_colmap(frame_indices: list[int], rig: RigParams, colmap_dir: Path, params: ColmapParams,
               report=lambda fraction, message: None, track=lambda items, **_: items) -> ColmapResult:
    """Extract, match (sequential, rig-verified) and map the views in colmap_dir; the largest model.

    ``track`` (Progress.track) shows each phase's progress: views extracted, pairs matched, frames
    registered by the mapper (its initial-pair and next-image callbacks)."""
    import pycolmap

    # COLMAP's own INFO/WARNING lines flood the terminal; keep them for --verbose (roomflow DEBUG)
    pycolmap.logging.minloglevel = 0 if log.isEnabledFor(logging.DEBUG) else 2
    pycolmap.set_random_seed(params.seed)
    database = colmap_dir / "database.db"
    database.unlink(missing_ok=True)
    K = rig.intrinsics()
    extraction = pycolmap.FeatureExtractionOptions(use_gpu=False, num_threads=params.num_threads)
    extraction.sift.max_num_features = params.max_features
    extraction.sift.first_octave = params.first_octave
    extraction.max_image_size = max(rig.size_px, 1)
    report(0.05, "extracting features")
    total = len(frame_indices) * len(rig.rotations())
    watched(lambda: pycolmap.extract_features(
        database, colmap_dir / "images",
        reader_options=pycolmap.ImageReaderOptions(mask_path=colmap_dir / "masks", camera_model="SIMPLE_PINHOLE",
                                                   camera_params=f"{K[0, 0]},{K[0, 2]},{K[1, 2]}"),
        camera_mode=pycolmap.CameraMode.PER_FOLDER, extraction_options=extraction),
        lambda: _count_rows(database, "keypoints"), total, "features (views)", track)
    with pycolmap.Database.open(database) as db:
        counts = [db.num_keypoints_for_image(image.image_id) for image in db.read_all_images()]
        median_features = float(np.median(counts)) if counts else 0.0
        if median_features < params.min_features:
            raise InputError(f"the frames are textureless: a median of {median_features:.0f} features per view "
                             f"(fewer than {params.min_features})",
                             hint="capture a room with visible texture (markers on plain walls), or lower min_features")
        pycolmap.apply_rig_config([rig_config(rig)], db)
    report(0.3, "matching")
    matching = pycolmap.FeatureMatchingOptions(use_gpu=False, num_threads=params.num_threads)
    matching.rig_verification = True
    matching.skip_image_pairs_in_same_frame = True
    large = len(frame_indices) >= params.global_from_frames
    if params.pairing in ("auto", "prematch", "same_view"):
        pairs_file = colmap_dir / "pairs.txt"
        pairs = []
        if params.pairing in ("auto", "prematch"):
            pairing = prematch_pairs(frame_features(database, params.prematch.features_per_frame, parse_image_name),
                                     params.prematch, len(rig.rotations()), track)
            pairs = list(pairing.view_pairs)
            log.info("pre-match: %d of %d frame pairs kept, %d view pairs", len(pairing.frame_pairs),
                     pairing.candidates, len(pairs))
        if matches_along_walk(params, len(frame_indices)):
            pairs = merged_pairs(pairs, view_pairs(frame_indices, rig, params.sequential_overlap, params.quadratic_overlap))
        pairs_file.write_text("".join(f"{a} {b}\n" for a, b in pairs))
        watched(lambda: pycolmap.match_image_pairs(
            database, matching_options=matching,
            pairing_options=pycolmap.ImportedPairingOptions(match_list_path=pairs_file)),
            lambda: _count_rows(database, "two_view_geometries"), len(pairs), "matching (view pairs)", track)
    else:
        pairing = pycolmap.SequentialPairingOptions(overlap=params.sequential_overlap,
                                                    quadratic_overlap=params.quadratic_overlap)
        watched(lambda: pycolmap.match_sequential(database, pairing_options=pairing, matching_options=matching),
                lambda: _count_rows(database, "two_view_geometries"), None, "matching (view pairs)", track)
    report(0.5, "mapping")
    sparse_dir = colmap_dir / "sparse"
    sparse_dir.mkdir(parents=True, exist_ok=True)
    if params.mapper == "global" or (params.mapper == "auto" and large):
        # GLOMAP poses every frame at once (no callback): a phase without a count, then the frames posed
        report(0.55, "mapping: global (GLOMAP), every frame at once")
        models = watched(lambda: pycolmap.global_mapping(database, colmap_dir / "images", sparse_dir,
                                                         global_options(params)),
                         lambda: 0, None, "mapping (global: rotations, positions, bundle adjustment)", track)
        registered_frames = max((len({parse_image_name(image.name)[0] for image in model.images.values()
                                      if image.has_pose}) for model in models.values()), default=0)
        for _ in track(range(registered_frames), total=len(frame_indices), desc="mapping (frames registered)"):
            pass
    else:
        models = incremental(database, colmap_dir, sparse_dir, params, len(frame_indices), track)
    if not models:
        raise InputError(f"COLMAP registered no view of {total}",
                         hint="the frames may be too far apart or textureless: sample more frames (ingest every_n)")
    model = max(models.values(), key=lambda rec: rec.num_reg_images())
    return _result(model, total, median_features, rig)


def incremental(database: Path, colmap_dir: Path, sparse_dir: Path, params: ColmapParams, frames: int, track):
    """COLMAP's incremental mapper (rig frames), frames registered counted from its callbacks."""
    import pycolmap

    mapping = pycolmap.IncrementalPipelineOptions(
        num_threads=params.num_threads, random_seed=params.seed, ba_refine_sensor_from_rig=False,
        ba_refine_focal_length=False, ba_refine_principal_point=False, ba_refine_extra_params=False)
    registered = [0]  # frames: the rig mapper registers a whole frame per step, two at the initial pair

    def registering(count: int):
        def callback() -> None:
            registered[0] += count
        return callback

    return watched(lambda: pycolmap.incremental_mapping(database, colmap_dir / "images", sparse_dir, mapping,
                                                        initial_image_pair_callback=registering(2),
                                                        next_image_callback=registering(1)),
                   lambda: registered[0], frames, "mapping (frames registered)", track, fill=False)


def global_options(params: ColmapParams):
    """GLOMAP (pycolmap.global_mapping) options: CPU, the rig and the intrinsics held fixed."""
    import pycolmap

    options = pycolmap.GlobalPipelineOptions()
    options.num_threads = params.num_threads
    options.random_seed = params.seed
    mapper = options.mapper
    mapper.num_threads = params.num_threads
    mapper.random_seed = params.seed
    mapper.refine_sensor_from_rig = False
    mapper.rotation_averaging.refine_sensor_from_rig = False
    mapper.global_positioning.refine_sensor_from_rig = False
    mapper.global_positioning.use_gpu = False
    adjustment = mapper.bundle_adjustment
    adjustment.refine_sensor_from_rig = False
    adjustment.refine_focal_length = False
    adjustment.refine_principal_point = False
    adjustment.refine_extra_params = False
    adjustment.ceres.use_gpu = False
    return options


def _result(model, total: int, median_features: float, rig: RigParams) -> ColmapResult:
    rotations = rig.rotations()
    views = []
    for image in model.images.values():
        if not image.has_pose:
            continue
        folder, file_name = image.name.split("/", 1)
        view_index, frame_index = int(folder[1:]), int(Path(file_name).stem.split("_")[1])
        pose = image.cam_from_world()
        camera = image.camera
        focal, cx, cy = camera.params[:3]
        name = view_name(frame_index, view_index)
        views.append(CameraView(name=name, image=f"{name}.jpg", width=camera.width, height=camera.height,
                                fx=focal, fy=focal, cx=cx, cy=cy, rotation=pose.rotation.matrix().tolist(),
                                translation=tuple(pose.translation.tolist()), frame_index=frame_index,
                                rotation_from_panorama=rotations[view_index].tolist()))
    views.sort(key=lambda v: (v.frame_index, v.name))
    ids = list(model.points3D.keys())
    points = np.array([model.points3D[i].xyz for i in ids]).reshape(-1, 3)
    colors = np.array([model.points3D[i].color for i in ids], dtype=np.uint8).reshape(-1, 3)
    errors = np.array([model.points3D[i].error for i in ids]).reshape(-1)
    cameras = CameraSet(frame="sfm", views=views, stats={"registered_views": len(views), "total_views": total})
    return ColmapResult(cameras, points, colors, errors, total, float(model.compute_mean_reprojection_error()),
                        median_features)
