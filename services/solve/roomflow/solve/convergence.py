"""Convergence-based stopping of the steady SIMPLE solve.

METHOD.md step 15 runs a fixed budget of 1000 iterations and states no tolerance. The stop used
here needs both, at the same iteration:

- the **initial residuals** (OpenFOAM's normalised residual of the first solve of each equation
  in an iteration) of U (every component), k, epsilon / omega at most ``tolerance`` (1e-4) and of
  p at most ``pressure_tolerance`` (1e-3). Reasoning: 1e-4 on the transported fields is the
  usual "engineering converged" level of a segregated solver (three orders below the first
  iterations); the pressure-correction residual is normalised against a much smaller
  imbalance and sits about an order above the others once the flow has settled, so an equal
  1e-4 on p would spend hundreds of iterations without changing the flow;
- the **monitor velocities** |U| at every monitor point (the occupied-zone points whose decay
  curves the report shows) changing by less than ``monitor_change`` (1 %) over the last
  ``monitor_window`` (100) iterations: (max - min) over the window <= 1 % of the current |U|,
  with |U| floored at ``speed_floor_m_s`` (a still corner needs no 1 % of nothing).

``iterations`` of the solve params is the cap; a run that reaches it unconverged says which
test failed, and the report marks it red.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import numpy as np
from pydantic import Field

from roomflow.core.contracts.metrics import ConvergenceRecord
from roomflow.core.foam import FoamLog
from roomflow.core.params import StageParams


class ConvergenceCriteria(StageParams):
    """When SIMPLE stops before the iteration cap (see the module docstring for the reasoning)."""

    enabled: bool = Field(default=True, description="False: run the whole iteration budget")
    tolerance: float = Field(default=1e-4, gt=0, description="initial residual of U, k, epsilon/omega")
    pressure_tolerance: float = Field(default=1e-3, gt=0, description="initial residual of p")
    monitor_change: float = Field(default=0.01, gt=0, description="allowed (max-min)/|U| of monitor speeds over the window")
    monitor_window: int = Field(default=100, ge=1, description="iterations the monitor speeds must hold still")
    speed_floor_m_s: float = Field(default=0.01, gt=0, description="|U| below this counts as this in the relative test, m/s")


def _residual_excess(residuals: dict[str, float], criteria: ConvergenceCriteria) -> list[str]:
    """Fields whose initial residual is above its tolerance, as 'name=value' strings."""
    excess = []
    for name, value in residuals.items():
        limit = criteria.pressure_tolerance if name in ("p", "p_rgh") else criteria.tolerance
        if value > limit:
            excess.append(f"{name}={value:.2g}>{limit:g}")
    return excess


class ConvergenceMonitor:
    """``stop_when`` callback for :func:`roomflow.core.foam.run_foam_app`: reads the U probes file
    as the solver writes it and answers a stop reason once residuals and monitors settle."""

    def __init__(self, criteria: ConvergenceCriteria, probe_file: Path | None, monitors: list[str], cap: int):
        self.criteria, self.probe_file, self.monitors, self.cap = criteria, probe_file, monitors, cap
        self.speeds: deque[np.ndarray] = deque(maxlen=criteria.monitor_window + 1)
        self._offset = 0
        self._partial = ""
        self.converged_at: int | None = None
        self.last_change: dict[str, float] = {}

    def _read_probes(self) -> None:
        if self.probe_file is None or not self.probe_file.exists():
            return
        with open(self.probe_file) as handle:
            handle.seek(self._offset)
            chunk = handle.read()
            self._offset = handle.tell()
        text = self._partial + chunk
        lines = text.split("\n")
        self._partial = lines.pop()
        for line in lines:
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            values = np.array(line.replace("(", " ").replace(")", " ").split()[1:], dtype=float)
            if values.size == 3 * len(self.monitors):
                self.speeds.append(np.linalg.norm(values.reshape(-1, 3), axis=1))

    def monitor_changes(self) -> dict[str, float] | None:
        """(max - min) / max(|U|, floor) per monitor over the window; None until the window is full."""
        if len(self.speeds) <= self.criteria.monitor_window:
            return None
        window = np.array(self.speeds)
        scale = np.maximum(window[-1], self.criteria.speed_floor_m_s)
        change = (window.max(axis=0) - window.min(axis=0)) / scale
        return dict(zip(self.monitors, change.tolist()))

    def __call__(self, log: FoamLog) -> str | None:
        self._read_probes()
        if not self.criteria.enabled or not log.residuals:
            return None
        iteration = len(log.residuals)
        if _residual_excess(log.residuals[-1], self.criteria):
            return None
        changes = self.monitor_changes() if self.monitors else {}
        if changes is None:
            return None
        self.last_change = changes
        if any(v > self.criteria.monitor_change for v in changes.values()):
            return None
        self.converged_at = iteration
        return f"converged at iteration {iteration}"

    def record(self, log: FoamLog) -> ConvergenceRecord:
        """The convergence record of the finished run."""
        self._read_probes()
        final = log.final_residuals
        changes = self.monitor_changes() if self.monitors else {}
        if changes is not None:
            self.last_change = changes
        converged = self.converged_at is not None
        if converged:
            reason = f"residuals and monitor speeds settled at iteration {self.converged_at}"
        else:
            problems = _residual_excess(final, self.criteria)
            if changes is None:
                problems.append(f"fewer than {self.criteria.monitor_window} iterations of monitor speeds")
            else:
                problems += [f"monitor {m} |U| changed {100 * v:.2g}% over {self.criteria.monitor_window} iterations"
                             for m, v in changes.items() if v > self.criteria.monitor_change]
            what = "stop test disabled" if not self.criteria.enabled else f"iteration cap {self.cap} reached"
            reason = f"{what}: " + ("; ".join(problems) or "criteria met only at the cap")
            converged = self.criteria.enabled and not problems
        return ConvergenceRecord(
            converged=converged, iterations=len(log.residuals), iteration_cap=self.cap, reason=reason,
            final_residuals=final, tolerance=self.criteria.tolerance,
            pressure_tolerance=self.criteria.pressure_tolerance, monitor_change=self.last_change,
            monitor_change_limit=self.criteria.monitor_change, monitor_window=self.criteria.monitor_window)
