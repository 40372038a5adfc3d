"""Lift 2D masks to 3D per category: multi-view votes, consensus, per-patch depth band (METHOD.md step 6).

Pass 1 (votes): every point is projected into every view (lambda [u v 1]^T = K (R X + t));
v_ij = 1 when it lands inside a kept mask of the category; c_j = sum_i v_ij, all categories in
one projection (a per-pixel category bit field). Points with c_j >= tau_mv are the consensus.
Addition to the published method (``min_vote_ratio`` rho, 0 turns it off): also require
c_j >= rho * n_j, n_j = the number of views whose image the point projects into. The absolute
tau_mv does not scale with the number of views: on classroom-mixed (320 views) background points
behind chairs collect 11-21 votes (tau_mv = 10) and the union of depth bands keeps 93% of the
consensus, so chair precision was 0.30; an object point is inside its masks in most views that
see it (median ratio 0.57 for chairs), background in few (median 0.25).
Pass 2 (depth band): per view, the consensus points that land inside that view's masks are
grouped into S_patch x S_patch pixel patches; a point is kept when its depth z lies within
median +- sigma * MAD of its patch in AT LEAST ONE view (union over views).

Occlusion: like the published method there is no z-buffer. A background point behind a chair
collects votes through the chair's masks; the depth band removes it, because within a patch the
visible chair surface dominates the depth distribution. Points hidden in one view (the back of a
chair) fall out of that view's band but are kept by a view that sees them (the union).

Scale: the cloud is ordered spatially into blocks of ``block_points`` (roomflow.lift.spatial);
per view, blocks whose bounding box lies outside the frustum are skipped. Memory bound:
N x (2 B cell key, transient + 4-8 B ordering + 2 B votes per category) + 12 B/point ordered
coordinates (memory-mapped under the work dir) + block_points x ~40 B working set + one view's
masks; pass 2 holds the consensus points (M x ~30 B). 90 M points, 4 categories: ~1.4 GB resident.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.errors import InputError
from roomflow.core.formats.masks import MaskIndex, read_view_labels
from roomflow.lift.projection import ViewProjector
from roomflow.lift.spatial import OrderedCloud, order_cloud
from roomflow.core.progress import Progress

log = logging.getLogger("roomflow.lift")


@dataclass(frozen=True)
class CategoryRule:
    """Per-category lifting parameters: S_patch in px of a ``reference_px`` wide view, sigma, tau_mv (views),
    min_vote_ratio rho (votes / views whose image holds the point; 0 = the published method)."""

    patch_px: int
    sigma: float
    tau_mv: int
    min_vote_ratio: float = 0.0


@dataclass
class LiftResult:
    votes: dict[str, np.ndarray]  # category -> (N,) uint16 votes, input order
    kept: dict[str, np.ndarray]  # category -> sorted input indices of the lifted points
    consensus: dict[str, int]
    point_views: int  # point-view projections actually computed (after culling)
    point_views_total: int  # N x views
    blocks_culled: float  # fraction of (block, view) pairs skipped


def view_bits(masks_dir: Path, index: MaskIndex, view_name: str, categories: list[str]) -> np.ndarray:
    """(H*W + 1,) uint8: bit c set where a kept mask of categories[c] covers the pixel; last entry 0 (outside)."""
    view = index.views[view_name]
    bits = np.zeros(view.height * view.width + 1, dtype=np.uint8)
    for bit, category in enumerate(categories):
        labels = read_view_labels(masks_dir, view_name, category)
        if labels.shape != (view.height, view.width):
            raise InputError(f"masks of {view_name}/{category} are {labels.shape}, index says "
                             f"{(view.height, view.width)}", hint="re-run segment")
        scores = np.asarray(view.scores.get(category, []), dtype=float)
        if len(scores) and (scores >= index.score_threshold).all():
            inside = labels.ravel() > 0  # the usual case: segment writes kept masks only
        else:
            kept_label = np.r_[False, scores >= index.score_threshold]  # label 0 = background
            inside = kept_label[np.minimum(labels.ravel(), len(scores))]
        if bit == 0:
            bits[:-1] = inside
        else:
            bits[:-1] |= inside.view(np.uint8) << np.uint8(bit)
    return bits


def check_masks(cameras: CameraSet, index: MaskIndex) -> list[str]:
    """Names of the camera views that have masks; InputError when the mask set does not fit the cameras."""
    camera_names = {view.name: view for view in cameras.views}
    unknown = [name for name in index.views if name not in camera_names]
    if unknown:
        raise InputError(f"lift: {len(unknown)} mask views are not in the camera set (e.g. {unknown[:3]})",
                         hint="segment the same camera set that lift is given")
    for name, view_masks in index.views.items():
        view = camera_names[name]
        if (view_masks.width, view_masks.height) != (view.width, view.height):
            raise InputError(f"lift: masks of {name} are {view_masks.width}x{view_masks.height}, the camera is "
                             f"{view.width}x{view.height}", hint="segment the same camera set that lift is given")
    missing = [v.name for v in cameras.views if v.name not in index.views]
    if missing:
        log.warning("lift: %d camera views have no masks and cast no votes (e.g. %s)", len(missing), missing[:3])
    return [v.name for v in cameras.views if v.name in index.views]


def _band_keep(patch: np.ndarray, depth: np.ndarray, sigma: float, mad_floor: float) -> np.ndarray:
    """Boolean per entry: |depth - median(patch)| <= sigma * max(MAD(patch), mad_floor)."""
    order = np.lexsort((depth, patch))
    p, d = patch[order], depth[order]
    starts = np.flatnonzero(np.r_[True, p[1:] != p[:-1]])
    counts = np.diff(np.r_[starts, len(p)])
    lo, hi = starts + (counts - 1) // 2, starts + counts // 2
    median = np.repeat((d[lo] + d[hi]) * 0.5, counts)
    deviation = np.abs(d - median)
    group = np.repeat(np.arange(len(starts)), counts)
    deviation_sorted = deviation[np.lexsort((deviation, group))]
    mad = np.maximum((deviation_sorted[lo] + deviation_sorted[hi]) * 0.5, mad_floor)
    keep = np.empty(len(p), dtype=bool)
    keep[order] = deviation <= sigma * np.repeat(mad, counts)
    return keep


def lift_categories(cloud: np.ndarray, cameras: CameraSet, masks_dir: Path, index: MaskIndex,
                    rules: dict[str, CategoryRule], mad_floor: float, reference_px: int = 1200,
                    block_points: int = 65_536, scratch: Path | None = None,
                    progress: Progress | None = None) -> LiftResult:
    """Votes and lifted points of each category in ``rules`` (see the module docstring)."""
    categories = list(rules)
    if len(categories) > 8:
        raise InputError("lift handles at most 8 categories per run", hint="split params.categories")
    names = check_masks(cameras, index)
    projectors = [ViewProjector.of(cameras.view(name)) for name in names]
    ordered: OrderedCloud = order_cloud(cloud, block_points, scratch)
    count = len(cloud)
    votes = {c: np.zeros(count, dtype=np.uint16) for c in categories}
    seen = np.zeros(count, dtype=np.uint16)  # n_j: views whose image holds the point
    computed, pairs_skipped, hits = 0, 0, 0
    steps = 2 * len(projectors)
    for step, projector in enumerate(projectors):
        bits = view_bits(masks_dir, index, projector.name, categories)
        for b in range(ordered.blocks):
            if not projector.sees_box(ordered.lows[b], ordered.highs[b]):
                pairs_skipped += 1
                continue
            lo, hi = ordered.starts[b], ordered.starts[b + 1]
            flat, _, _ = projector.pixels(np.asarray(ordered.xyz[:, lo:hi]))
            computed += hi - lo
            in_image = flat >= 0
            seen[lo:hi] += in_image
            hits += int(np.count_nonzero(in_image))
            point_bits = bits[flat]  # flat = -1 reads the trailing 0
            for bit, category in enumerate(categories):
                votes[category][lo:hi] += (point_bits >> bit) & 1
        if progress is not None:
            progress.report((step + 1) / steps, f"votes {step + 1}/{len(projectors)}")
    if hits == 0:
        raise InputError("lift: no point of the cloud projects into any camera view (cloud outside every frustum)",
                         hint="the cloud and the cameras must be in the same frame (both room or both sfm)")
    consensus = {c: np.flatnonzero((votes[c] >= rules[c].tau_mv)
                                   & (votes[c] >= rules[c].min_vote_ratio * seen.astype(np.float32)))
                 for c in categories}
    keep = {c: np.zeros(len(consensus[c]), dtype=bool) for c in categories}
    points = {c: np.asarray(ordered.xyz[:, consensus[c]]) if len(consensus[c]) else np.zeros((3, 0), np.float32)
              for c in categories}
    block_of = {c: np.searchsorted(ordered.starts, consensus[c], side="right") - 1 for c in categories}
    for step, projector in enumerate(projectors):
        bits = view_bits(masks_dir, index, projector.name, categories)
        for bit, category in enumerate(categories):
            if not len(consensus[category]):
                continue
            rule = rules[category]
            patch = max(2, int(round(rule.patch_px * projector.width / reference_px)))
            columns = -(-projector.width // patch)
            visible_blocks = [b for b in np.unique(block_of[category])
                              if projector.sees_box(ordered.lows[b], ordered.highs[b])]
            if not visible_blocks:
                continue
            selected = np.flatnonzero(np.isin(block_of[category], visible_blocks))
            flat, depth, col = projector.pixels(points[category][:, selected])
            computed += len(selected)
            inside = ((bits[flat] >> bit) & 1).astype(bool)
            if not inside.any():
                continue
            flat, depth, col, selected = flat[inside], depth[inside], col[inside], selected[inside]
            patch_id = (flat // projector.width // patch) * columns + col // patch
            keep[category][selected[_band_keep(patch_id, depth, rule.sigma, mad_floor)]] = True
        if progress is not None:
            progress.report((len(projectors) + step + 1) / steps, f"depth band {step + 1}/{len(projectors)}")
    out_votes, kept = {}, {}
    for category in categories:
        restored = np.empty(count, dtype=np.uint16)
        restored[ordered.order] = votes[category]
        out_votes[category] = restored
        kept[category] = np.sort(ordered.order[consensus[category][keep[category]]]).astype(np.int64)
    total_pairs = max(1, ordered.blocks * len(projectors))
    return LiftResult(votes=out_votes, kept=kept, consensus={c: int(len(consensus[c])) for c in categories},
                      point_views=int(computed), point_views_total=int(count) * len(projectors),
                      blocks_culled=pairs_skipped / total_pairs)
