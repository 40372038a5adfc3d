"""The evaluate stage's report (evaluation.json): accuracy of a predicted scene against the true one.

Errors in cm (centres, sizes), deg (yaw, modulo the true object's symmetry) and % (shell, volume);
written by roomflow.evaluate, read by benches, measurement scripts and the run report.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydantic import BaseModel, Field, computed_field


class Match(BaseModel):
    true_id: str
    pred_id: str
    centre_error_cm: float
    yaw_error_deg: float | None = None
    size_error_cm: float | None = None


class Stats(BaseModel):
    """median / p95 / max of a list of errors (None when empty)."""

    median: float | None = None
    p95: float | None = None
    max: float | None = None

    @classmethod
    def of(cls, values: Sequence[float]) -> "Stats":
        if not len(values):
            return cls()
        array = np.asarray(values, dtype=float)
        return cls(median=float(np.median(array)), p95=float(np.percentile(array, 95)), max=float(array.max()))


class CategoryScore(BaseModel):
    """Detection and pose accuracy of one category (objects) or patch kind (supply / exhaust)."""

    name: str
    true_count: int
    pred_count: int
    count_error: int = Field(description="pred_count - true_count")
    matched: int
    precision: float | None = Field(description="matched / pred_count (None without predictions)")
    recall: float | None = Field(description="matched / true_count (None without true objects)")
    centre_error_cm: Stats
    yaw_error_deg: Stats = Field(default_factory=Stats)
    size_error_cm: Stats = Field(default_factory=Stats)
    matches: list[Match] = Field(default_factory=list)
    missed: list[str] = Field(default_factory=list, description="true ids with no match")
    spurious: list[str] = Field(default_factory=list, description="predicted ids with no match")


class ShellScore(BaseModel):
    true_size: tuple[float, float, float]
    pred_size: tuple[float, float, float]
    error_pct: tuple[float, float, float] = Field(description="(pred - true) / true x 100 for Lx, Ly, H")
    max_abs_error_pct: float
    volume_error_pct: float
    tiers_true: int
    tiers_pred: int


class EvaluationReport(BaseModel):
    """What `roomflow evaluate` prints and writes; every reconstruction issue reports through it."""

    gate_m: float
    patch_gate_m: float
    categories: dict[str, CategoryScore]
    patches: dict[str, CategoryScore]
    shell: ShellScore

    @computed_field  # type: ignore[prop-decorator]
    @property
    def perfect(self) -> bool:
        """True when every count matches and every error is (numerically) zero."""
        scores = list(self.categories.values()) + list(self.patches.values())
        for score in scores:
            if score.count_error or score.missed or score.spurious:
                return False
            for stats in (score.centre_error_cm, score.yaw_error_deg, score.size_error_cm):
                if stats.max is not None and stats.max > 1e-6:
                    return False
        return self.shell.max_abs_error_pct < 1e-6

    def table(self) -> str:
        """A readable multi-line summary for the terminal."""
        def fmt(value, spec=".1f"):
            return "-" if value is None else format(value, spec)

        header = (f"{'what':<10}{'true':>6}{'pred':>6}{'err':>5}{'prec':>6}{'rec':>6}"
                  f"{'ctr med':>9}{'ctr p95':>9}{'yaw med':>9}{'yaw p95':>9}{'size med':>9}")
        lines = [f"objects (gate {self.gate_m} m; centre cm, yaw deg, size cm)", header]
        for group in (self.categories, self.patches):
            if group is self.patches:
                lines.append(f"ceiling patches (gate {self.patch_gate_m} m)")
            for score in group.values():
                lines.append(
                    f"{score.name:<10}{score.true_count:>6}{score.pred_count:>6}{score.count_error:>+5d}"
                    f"{fmt(score.precision, '.2f'):>6}{fmt(score.recall, '.2f'):>6}"
                    f"{fmt(score.centre_error_cm.median):>9}{fmt(score.centre_error_cm.p95):>9}"
                    f"{fmt(score.yaw_error_deg.median):>9}{fmt(score.yaw_error_deg.p95):>9}"
                    f"{fmt(score.size_error_cm.median):>9}")
        shell = self.shell
        lines.append(f"shell: true {tuple(round(v, 3) for v in shell.true_size)} m, pred "
                     f"{tuple(round(v, 3) for v in shell.pred_size)} m, error "
                     f"{', '.join(f'{e:+.2f}' for e in shell.error_pct)} % (Lx, Ly, H); volume {shell.volume_error_pct:+.2f} %")
        lines.append(f"perfect: {'yes' if self.perfect else 'no'}")
        return "\n".join(lines)
