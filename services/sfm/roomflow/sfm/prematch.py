"""Which rig views to match: a cheap pre-match of whole 360 frames with a subset of COLMAP's own SIFT.

Matching every view of a frame with every view of its neighbours wastes most pairs, and matching view
k only with view k of the next frames misses the frames walked the other way (a serpentine walk's
next lane: the panorama is turned by ~180 degrees, view k of one frame sees what view k+2 of the other
sees, so the lanes never link). Here each frame is the union of its views' strongest features; two
frames are pre-matched by nearest neighbours (ratio test, mutual), which says both whether the frames
see the same things and WHICH view of one sees what which view of the other sees. A coarse pass
(few features) scores every pair of frames, a fine pass re-scores each frame's best candidates; only
the view pairs sharing enough pre-matches go to COLMAP's full matching and verification. Nothing but
the images is used (no positions; the capture order only adds each frame's next two frames).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import Field

from roomflow.core.params import StageParams


class PrematchParams(StageParams):
    coarse_features: int = Field(default=128, ge=16, description=(
        "strongest features per frame of the coarse pass, which pre-matches every pair of frames"))
    candidates: int = Field(default=20, ge=1, description="frames per frame the coarse pass hands to the fine pass")
    features_per_frame: int = Field(default=512, ge=64, description=(
        "strongest (largest-scale) SIFT features of a frame's views used in the fine pass"))
    ratio: float = Field(default=0.8, gt=0, le=1, description="Lowe ratio test of the pre-match")
    partners: int = Field(default=10, ge=1, description="frames kept per frame: the most pre-matched ones")
    min_frame_matches: int = Field(default=12, ge=1, description="pre-matches below which two frames are not paired")
    min_view_matches: int = Field(default=4, ge=1, description="pre-matches below which two views are not matched")
    views_per_frame_pair: int = Field(default=12, ge=1, description="view pairs matched per frame pair (most pre-matched)")


@dataclass
class FrameFeatures:
    frame_index: int
    descriptors: np.ndarray  # (N, 128) float32, unit length
    views: np.ndarray  # (N,) view index of each feature
    image_names: dict[int, str] = field(default_factory=dict)  # view index -> COLMAP image name


@dataclass
class Pairing:
    view_pairs: list[tuple[str, str]]  # COLMAP image names
    frame_pairs: list[tuple[int, int, int]]  # (frame a, frame b, pre-matches), a < b
    candidates: int  # frame pairs pre-matched


def frame_features(database: Path, features_per_frame: int,
                   parse_name: Callable[[str], tuple[int, int]]) -> list[FrameFeatures]:
    """Per frame, the ``features_per_frame`` largest-scale features of its views (shared evenly)."""
    import pycolmap

    by_frame: dict[int, list[tuple[int, str, np.ndarray, np.ndarray]]] = {}
    with pycolmap.Database.open(database) as db:
        for image in db.read_all_images():
            frame_index, view_index = parse_name(image.name)
            keypoints = db.read_keypoints(image.image_id)
            descriptors = db.read_descriptors(image.image_id).data
            by_frame.setdefault(frame_index, []).append((view_index, image.name, keypoints, descriptors))
    frames = []
    for frame_index in sorted(by_frame):
        views = by_frame[frame_index]
        share = max(1, features_per_frame // len(views))
        chosen_descriptors, chosen_views, names = [], [], {}
        for view_index, name, keypoints, descriptors in views:
            names[view_index] = name
            if len(keypoints) == 0:
                continue
            scale = np.sqrt(np.abs(keypoints[:, 2] * keypoints[:, 5] - keypoints[:, 3] * keypoints[:, 4]))
            keep = np.argsort(-scale)[:share]
            chosen_descriptors.append(descriptors[keep].astype(np.float32))
            chosen_views.append(np.full(len(keep), view_index))
        descriptors = np.concatenate(chosen_descriptors) if chosen_descriptors else np.zeros((0, 128), np.float32)
        descriptors /= np.linalg.norm(descriptors, axis=1, keepdims=True) + 1e-9
        frames.append(FrameFeatures(frame_index, descriptors,
                                    np.concatenate(chosen_views) if chosen_views else np.zeros(0, int), names))
    return frames


def mutual_matches(a: np.ndarray, b: np.ndarray, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices (rows of ``a``, rows of ``b``) of mutual nearest neighbours passing the ratio test both
    ways; a and b are unit descriptors (squared distance = 2 - 2 a.b)."""
    if len(a) < 2 or len(b) < 2:
        return np.zeros(0, int), np.zeros(0, int)

    def best_two(similarity: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rows = np.arange(len(similarity))
        best = similarity.argmax(axis=1)
        first = similarity[rows, best].copy()
        similarity[rows, best] = -2.0
        second = similarity.max(axis=1)
        similarity[rows, best] = first
        return best, first, second

    similarity = a @ b.T
    best_ab, first_ab, second_ab = best_two(similarity)
    best_ba, first_ba, second_ba = best_two(np.ascontiguousarray(similarity.T))
    squared = ratio * ratio
    rows = np.arange(len(a))
    keep = (best_ba[best_ab] == rows) & (1.0 - first_ab < squared * (1.0 - second_ab)) \
        & (1.0 - first_ba[best_ab] < squared * (1.0 - second_ba[best_ab]))
    return rows[keep], best_ab[keep]


def view_match_counts(a: FrameFeatures, b: FrameFeatures, ratio: float, views: int) -> np.ndarray:
    """(views, views) pre-matches between view i of ``a`` and view j of ``b``."""
    counts = np.zeros((views, views), int)
    rows, cols = mutual_matches(a.descriptors, b.descriptors, ratio)
    np.add.at(counts, (a.views[rows], b.views[cols]), 1)
    return counts


def coarse(frames: list[FrameFeatures], count: int) -> list[FrameFeatures]:
    """The first ``count`` features of each frame, shared evenly over its views (features are stored
    strongest first per view)."""
    subset = []
    for frame in frames:
        views = np.unique(frame.views)
        share = max(1, count // max(len(views), 1))
        keep = np.concatenate([np.flatnonzero(frame.views == view)[:share] for view in views]) if len(views) else \
            np.zeros(0, int)
        subset.append(FrameFeatures(frame.frame_index, frame.descriptors[keep], frame.views[keep], frame.image_names))
    return subset


def _best_two(similarity: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index of the largest value along ``axis``, the largest and the second largest (array left as it was)."""
    best = similarity.argmax(axis=axis)
    index = np.expand_dims(best, axis)
    first = np.take_along_axis(similarity, index, axis)
    np.put_along_axis(similarity, index, -3.0, axis)
    second = similarity.max(axis=axis)
    np.put_along_axis(similarity, index, first, axis)
    return best, np.squeeze(first, axis), second


def coarse_scores(frames: list[FrameFeatures], ratio: float, track=lambda items, **_: items) -> np.ndarray:
    """(n, n) mutual ratio-test matches between every two frames, as ``mutual_matches`` counts them,
    frame i against all later frames in one product (features padded to one count, pads never match)."""
    count = len(frames)
    size = max([len(frame.descriptors) for frame in frames] + [2])
    stacked = np.zeros((count, size, 128), np.float32)
    valid = np.zeros((count, size), bool)
    for index, frame in enumerate(frames):
        stacked[index, :len(frame.descriptors)] = frame.descriptors
        valid[index, :len(frame.descriptors)] = True
    squared = ratio * ratio
    scores = np.zeros((count, count))
    for i in track(range(count - 1), desc="pre-matching (frames, coarse)"):
        others = count - i - 1
        # similarity[b, r, c]: feature r of frame i with feature c of frame i+1+b
        similarity = np.einsum("rd,bcd->brc", stacked[i], stacked[i + 1:], optimize=True)
        similarity[:, ~valid[i], :] = -2.0
        similarity[~valid[i + 1:][:, None, :].repeat(size, axis=1)] = -2.0
        best_ab, first_ab, second_ab = _best_two(similarity, axis=2)  # (b, r): frame i's features in frame b
        best_ba, first_ba, second_ba = _best_two(similarity, axis=1)  # (b, c): frame b's features in frame i
        blocks = np.arange(others)[:, None]
        rows = np.arange(size)[None, :]
        keep = (best_ba[blocks, best_ab] == rows) & valid[i][None, :] & (first_ab > -2.0) \
            & (1.0 - first_ab < squared * (1.0 - second_ab)) \
            & (1.0 - first_ba[blocks, best_ab] < squared * (1.0 - second_ba[blocks, best_ab]))
        scores[i, i + 1:] = scores[i + 1:, i] = keep.sum(axis=1)
    return scores


def prematch_pairs(frames: list[FrameFeatures], params: PrematchParams, views: int,
                   track=lambda items, **_: items) -> Pairing:
    """Frame pairs and, within each, the view pairs sharing at least ``min_view_matches`` pre-matches.

    Coarse pass: every pair of frames with ``coarse_features`` per frame; each frame's ``candidates``
    best and its two neighbours in order go to the fine pass (``features_per_frame``), which keeps each
    frame's ``partners`` most pre-matched frames (and always the next frame)."""
    count = len(frames)
    scores = coarse_scores(coarse(frames, params.coarse_features), params.ratio, track)
    candidates = {(i, j) for i in range(count) for j in (i + 1, i + 2) if j < count}
    for i in range(count):
        for j in np.argsort(-scores[i])[:params.candidates]:
            if j != i:
                candidates.add((min(i, int(j)), max(i, int(j))))
    counts: dict[tuple[int, int], np.ndarray] = {}
    for i, j in track(sorted(candidates), desc="pre-matching (frame pairs)"):
        counts[(i, j)] = view_match_counts(frames[i], frames[j], params.ratio, views)
    totals = {pair: int(matrix.sum()) for pair, matrix in counts.items()}
    chosen: set[tuple[int, int]] = {(i, i + 1) for i in range(count - 1)}
    for i in range(count):
        mine = sorted(((total, pair) for pair, total in totals.items() if i in pair and total >= params.min_frame_matches),
                      reverse=True)
        chosen |= {pair for _, pair in mine[:params.partners]}
    view_pairs, frame_pairs = [], []
    for i, j in sorted(chosen):
        matrix = counts[(i, j)]
        frame_pairs.append((frames[i].frame_index, frames[j].frame_index, int(matrix.sum())))
        order = np.argsort(-matrix, axis=None, kind="stable")[:params.views_per_frame_pair]
        for flat in order:
            a, b = divmod(int(flat), views)
            if matrix[a, b] < params.min_view_matches:
                break
            if a in frames[i].image_names and b in frames[j].image_names:
                view_pairs.append((frames[i].image_names[a], frames[j].image_names[b]))
    return Pairing(view_pairs, frame_pairs, len(candidates))
