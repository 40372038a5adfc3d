"""Pre-matching frames picks the view pairs that see the same things, whatever way the camera faces."""

import cv2
import numpy as np
import pytest

from roomflow.core.geometry.rig import RigParams
from roomflow.sfm.colmap_rig import (ColmapParams, colmap_image_name, matches_along_walk, merged_pairs,
                                     parse_image_name, view_pairs, write_views)
from roomflow.sfm.prematch import PrematchParams, frame_features, prematch_pairs
from roomflow.sfm.stage import frame_ranges, registration_shortfall


def textured_panorama(width: int = 1024, seed: int = 0) -> np.ndarray:
    """An equirect image of blobs at several scales (plenty of SIFT features, none repeated)."""
    rng = np.random.default_rng(seed)
    image = np.zeros((width // 2, width, 3), np.float32)
    for sigma in (2, 6, 18):
        noise = rng.normal(size=(width // 2, width, 3)).astype(np.float32)
        image += cv2.GaussianBlur(noise, (0, 0), sigma) * sigma
    image = (image - image.min()) / (image.max() - image.min()) * 255
    return image.astype(np.uint8)


def test_a_frame_walked_the_other_way_pairs_view_k_with_view_k_plus_2(tmp_path):
    """Frame 1 is frame 0 turned by 180 degrees of yaw (a serpentine walk's next lane): what view k of
    frame 0 sees, view k+2 of frame 1 sees. Same-view pairing (k with k, k+-1) never pairs them; the
    pre-match pairs exactly those."""
    pycolmap = pytest.importorskip("pycolmap")
    pycolmap.logging.minloglevel = 2
    panorama = textured_panorama()
    frames = []
    for index, image in enumerate((panorama, np.roll(panorama, panorama.shape[1] // 2, axis=1))):
        path = tmp_path / f"frame_{index}.jpg"
        cv2.imwrite(str(path), image)
        frames.append((index, path))
    rig = RigParams(size_px=256)
    colmap_dir = tmp_path / "colmap"
    write_views(frames, rig, tmp_path / "views", colmap_dir)
    database = colmap_dir / "database.db"
    extraction = pycolmap.FeatureExtractionOptions(use_gpu=False)
    extraction.sift.max_num_features = 1024
    pycolmap.extract_features(database, colmap_dir / "images", camera_mode=pycolmap.CameraMode.PER_FOLDER,
                              reader_options=pycolmap.ImageReaderOptions(mask_path=colmap_dir / "masks"),
                              extraction_options=extraction)
    turned = {(colmap_image_name(0, ring * 4 + k), colmap_image_name(1, ring * 4 + (k + 2) % 4))
              for ring in (0, 1) for k in range(4)}
    assert not turned & set(view_pairs([0, 1], rig, 1, False))  # the old pairing misses every one
    pairing = prematch_pairs(frame_features(database, 512, parse_image_name),
                             PrematchParams(views_per_frame_pair=8), len(rig.rotations()))
    assert [(a, b) for a, b, _ in pairing.frame_pairs] == [(0, 1)]
    assert set(pairing.view_pairs) == turned


def test_the_shortfall_line_names_the_share_and_the_frames_left_out():
    assert frame_ranges([3, 4, 5, 9, 11, 12]) == "3-5, 9, 11-12"
    line = registration_shortfall(264, 768, 0.98, list(range(96)), set(range(20, 53)))
    assert line == ("SfM registered 264 of 768 views (34%; at least 98% needed): frames 0-19, 53-95 "
                    "did not join the model")


def test_the_batched_coarse_pass_counts_what_pairwise_matching_counts():
    """coarse_scores (every frame against all later ones in one product, pads for short frames) gives
    the pairwise mutual ratio-test counts exactly; frames sharing features score, unrelated ones hardly."""
    from roomflow.sfm.prematch import FrameFeatures, coarse_scores, mutual_matches

    rng = np.random.default_rng(1)
    base = rng.random((64, 128)).astype(np.float32)
    frames = []
    for index, size in enumerate((64, 40, 64, 3, 64)):
        own = rng.random((size, 128)).astype(np.float32)
        if index in (0, 2):  # frames 0 and 2 see the same 48 things, slightly changed
            own[:48] = base[:48] + rng.normal(scale=0.01, size=(48, 128)).astype(np.float32)
        own /= np.linalg.norm(own, axis=1, keepdims=True)
        frames.append(FrameFeatures(index, own, np.arange(size) % 8))
    scores = coarse_scores(frames, 0.8)
    for i in range(5):
        for j in range(i + 1, 5):
            assert scores[i, j] == scores[j, i] == len(mutual_matches(frames[i].descriptors, frames[j].descriptors, 0.8)[0])
    assert scores[0, 2] >= 40 and scores[0, 1] < 5


def test_small_captures_match_along_the_walk_too_large_ones_only_prematched():
    """pairing auto: below global_from_frames the along-walk (same_view) pairs join the prematch ones — with
    prematch alone `make demo` (24 frames) kept 2.3 k sparse points and lost its tables and vents."""
    auto = ColmapParams()
    assert auto.pairing == "auto" and matches_along_walk(auto, 24) and not matches_along_walk(auto, 96)
    assert not matches_along_walk(ColmapParams(pairing="prematch"), 24)
    assert matches_along_walk(ColmapParams(pairing="same_view"), 96)
    assert merged_pairs([("a", "b")], [("b", "a"), ("a", "c")]) == [("a", "b"), ("a", "c")]
