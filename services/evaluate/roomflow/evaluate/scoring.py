"""Accuracy of a predicted scene against the true one (room frame, metres in, cm / deg / % out).

Objects are matched per category by a Hungarian assignment (scipy linear_sum_assignment) on the
3D distance between their pose positions (footprint centre on the floor); a pair farther apart
than the gate is not a match. Per matched pair:
- centre error: |p_pred - p_true| in cm;
- yaw error: |yaw_pred - yaw_true| modulo the TRUE object's yaw symmetry (roomflow.core.assets), deg;
- size error: Euclidean norm of (size_pred - size_true) over (x, y, z) in the object frame, cm.
Shell: signed per-dimension error (pred - true) / true in %. Patches: supply and exhaust are
matched by kind the same way on their ceiling centres (x, y), errors in cm.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy.optimize import linear_sum_assignment

from roomflow.core.assets import yaw_symmetry_deg
from roomflow.core.contracts.evaluation import CategoryScore, EvaluationReport, Match, ShellScore, Stats
from roomflow.core.contracts.scene import Scene
from roomflow.core.params import StageParams


class EvaluateParams(StageParams):
    gate_m: float = Field(default=0.5, gt=0, description="largest centre distance of a match, metres")
    patch_gate_m: float = Field(default=0.5, gt=0, description="largest ceiling-patch centre distance of a match, metres")


def yaw_difference_deg(yaw_a: float, yaw_b: float, symmetry_deg: float = 360.0) -> float:
    """Smallest absolute yaw difference modulo the symmetry period, degrees (0..symmetry/2)."""
    difference = (yaw_a - yaw_b) % symmetry_deg
    return float(min(difference, symmetry_deg - difference))


def assign(true_xyz: np.ndarray, pred_xyz: np.ndarray, gate: float) -> list[tuple[int, int, float]]:
    """Hungarian matching on Euclidean distance; pairs (true index, pred index, distance) within the gate."""
    if not len(true_xyz) or not len(pred_xyz):
        return []
    cost = np.linalg.norm(true_xyz[:, None, :] - pred_xyz[None, :, :], axis=2)
    gated = np.where(cost <= gate, cost, gate * 1e3 + cost)  # out-of-gate pairs only as a last resort
    rows, cols = linear_sum_assignment(gated)
    return [(int(r), int(c), float(cost[r, c])) for r, c in zip(rows, cols) if cost[r, c] <= gate]


def _score(name: str, true_ids, pred_ids, pairs, extra) -> CategoryScore:
    matches = [Match(true_id=true_ids[t], pred_id=pred_ids[p], centre_error_cm=d * 100, **extra(t, p)) for t, p, d in pairs]
    matched_true = {t for t, _, _ in pairs}
    matched_pred = {p for _, p, _ in pairs}
    return CategoryScore(
        name=name, true_count=len(true_ids), pred_count=len(pred_ids), count_error=len(pred_ids) - len(true_ids),
        matched=len(pairs), precision=len(pairs) / len(pred_ids) if pred_ids else None,
        recall=len(pairs) / len(true_ids) if true_ids else None,
        centre_error_cm=Stats.of([m.centre_error_cm for m in matches]),
        yaw_error_deg=Stats.of([m.yaw_error_deg for m in matches if m.yaw_error_deg is not None]),
        size_error_cm=Stats.of([m.size_error_cm for m in matches if m.size_error_cm is not None]),
        matches=matches, missed=[true_ids[i] for i in range(len(true_ids)) if i not in matched_true],
        spurious=[pred_ids[i] for i in range(len(pred_ids)) if i not in matched_pred])


def evaluate_scenes(truth: Scene, pred: Scene, params: EvaluateParams | None = None) -> EvaluationReport:
    """Score ``pred`` against ``truth``: per-category detection, pose, size, shell and patch errors."""
    params = params or EvaluateParams()
    categories: dict[str, CategoryScore] = {}
    for category in sorted({o.category for o in truth.objects} | {o.category for o in pred.objects}):
        true_objs = [o for o in truth.objects if o.category == category]
        pred_objs = [o for o in pred.objects if o.category == category]
        pairs = assign(np.array([o.pose.position for o in true_objs], float).reshape(-1, 3),
                       np.array([o.pose.position for o in pred_objs], float).reshape(-1, 3), params.gate_m)

        def extra(t, p, true_objs=true_objs, pred_objs=pred_objs):
            a, b = true_objs[t], pred_objs[p]
            return {"yaw_error_deg": yaw_difference_deg(b.pose.yaw_deg, a.pose.yaw_deg, yaw_symmetry_deg(a)),
                    "size_error_cm": float(np.linalg.norm(np.subtract(b.size, a.size)) * 100)}

        categories[category] = _score(category, [o.id for o in true_objs], [o.id for o in pred_objs], pairs, extra)

    patches: dict[str, CategoryScore] = {}
    for kind in ("supply", "exhaust"):
        true_p = [p for p in truth.patches if p.kind == kind]
        pred_p = [p for p in pred.patches if p.kind == kind]
        if not true_p and not pred_p:
            continue
        pairs = assign(np.array([p.centre for p in true_p], float).reshape(-1, 2),
                       np.array([p.centre for p in pred_p], float).reshape(-1, 2), params.patch_gate_m)

        def patch_extra(t, p, true_p=true_p, pred_p=pred_p):
            return {"size_error_cm": float(np.linalg.norm(np.subtract(pred_p[p].size, true_p[t].size)) * 100)}

        patches[kind] = _score(kind, [p.id for p in true_p], [p.id for p in pred_p], pairs, patch_extra)

    true_size, pred_size = np.array(truth.shell.size), np.array(pred.shell.size)
    error_pct = (pred_size - true_size) / true_size * 100
    shell = ShellScore(true_size=tuple(true_size), pred_size=tuple(pred_size), error_pct=tuple(float(e) for e in error_pct),
                       max_abs_error_pct=float(np.abs(error_pct).max()),
                       volume_error_pct=float((pred.shell.volume - truth.shell.volume) / truth.shell.volume * 100),
                       tiers_true=len(truth.shell.tiers), tiers_pred=len(pred.shell.tiers))
    return EvaluationReport(gate_m=params.gate_m, patch_gate_m=params.patch_gate_m, categories=categories,
                            patches=patches, shell=shell)
