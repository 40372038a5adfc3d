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

**Time-averaged fallback** (``average_window`` > 0): a flow that has no steady solution on its
mesh (jets flapping in a furnished room) never passes the tests above; SIMPLE's iterations then
wander around a mean. The solve averages U, p, phi, nut and the turbulence fields (fieldAverage)
over the last ``average_window`` iterations before the cap and, when the run reaches the cap
unconverged, uses those means (the mean of conservative fluxes is conservative, so the scalar run
keeps its mass balance). It is recorded as ``time-averaged`` (not ``converged``) when the mean is
stationary: at every monitor, the mean velocity's magnitude |mean U| over the window's first half
and over its second half differ by at most ``average_monitor_change`` (10 %) of |mean U| over the
whole window (a split-window stationarity test; a flow still drifting fails it); else ``not
converged`` (red). 10 % is looser than the steady test's 1 % because the monitor sits in the
occupied zone's slow air (about 0.05 m/s in the furnished classroom), where the flapping jets'
excursions are largest relative to the mean.

**Energy balance** (thermal solves, ``balance`` given): with adiabatic walls the heat the sources
put in leaves with the air; a buoyant run is not ``converged`` (nor ``time-averaged``) while the
enthalpy the vents carry out differs from the heat in by more than ``energy_balance_tolerance``
(2 %, the issue's test) at the stop (over the averaging window for a time-averaged run). The stop
test asks it only once residuals and monitors have settled; it is necessary, not sufficient (a run
started at the well-mixed temperature closes it at iteration 1), hence on top of the others.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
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
    average_window: int = Field(default=300, ge=0, description="iterations before the cap whose mean fields are used "
                                                              "when SIMPLE has not converged at the cap (0, or more "
                                                              "than half the cap: off)")
    average_monitor_change: float = Field(default=0.1, gt=0, description="allowed difference of each monitor's |mean U| "
                                                                        "over the window's two halves, over |mean U|")
    energy_balance_tolerance: float = Field(default=0.02, gt=0, description="thermal solves: allowed |enthalpy out / "
                                                                            "heat in - 1| of a converged run")

    def average_start(self, cap: int) -> int | None:
        """The iteration after which fieldAverage starts, ``average_window`` before the cap; None (no
        averaging) when the window is off or longer than half the cap (the start-up transient is
        never averaged)."""
        if not self.enabled or self.average_window <= 0 or 2 * self.average_window > cap:
            return None
        return cap - self.average_window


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

    def __init__(self, criteria: ConvergenceCriteria, probe_file: Path | None, monitors: list[str], cap: int,
                 balance: Callable[[int | None], float | None] | None = None):
        """``balance(averaged_after)``: the energy balance's closure error (enthalpy out / heat in - 1)
        at the last iteration (None) or over the iterations after ``averaged_after``; None: no heat."""
        self.criteria, self.probe_file, self.monitors, self.cap = criteria, probe_file, monitors, cap
        self.balance = balance
        self.balance_error: float | None = None  # the last closure error asked for
        self.speeds: deque[np.ndarray] = deque(maxlen=criteria.monitor_window + 1)
        self.history: list[tuple[float, np.ndarray]] = []  # (iteration, monitor velocity vectors (n, 3), m/s)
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
            columns = line.replace("(", " ").replace(")", " ").split()
            values = np.array(columns[1:], dtype=float)
            if values.size == 3 * len(self.monitors):
                vectors = values.reshape(-1, 3)
                self.speeds.append(np.linalg.norm(vectors, axis=1))
                self.history.append((float(columns[0]), vectors))

    def monitor_changes(self) -> dict[str, float] | None:
        """(max - min) / max(|U|, floor) per monitor over the window; None until the window is full."""
        if len(self.speeds) <= self.criteria.monitor_window:
            return None
        window = np.array(self.speeds)
        scale = np.maximum(window[-1], self.criteria.speed_floor_m_s)
        change = (window.max(axis=0) - window.min(axis=0)) / scale
        return dict(zip(self.monitors, change.tolist()))

    def average_changes(self, start: int) -> dict[str, float] | None:
        """Per monitor: | |mean U| over the first half - |mean U| over the second half | of the
        iterations after ``start``, over max(|mean U| of all of them, floor); None if < 2 samples."""
        vectors = np.array([v for t, v in self.history if t > start])
        if len(vectors) < 2 or not self.monitors:
            return None
        half = len(vectors) // 2
        first, second = (np.linalg.norm(part.mean(axis=0), axis=1) for part in (vectors[:half], vectors[half:]))
        scale = np.maximum(np.linalg.norm(vectors.mean(axis=0), axis=1), self.criteria.speed_floor_m_s)
        return dict(zip(self.monitors, (np.abs(first - second) / scale).tolist()))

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
        if self._balance_problem(None) is not None:
            return None
        self.converged_at = iteration
        return f"converged at iteration {iteration}"

    def _balance_problem(self, averaged_after: int | None) -> str | None:
        """Why the energy balance fails the criterion (None: it holds, or no balance to check)."""
        if self.balance is None:
            return None
        try:
            self.balance_error = self.balance(averaged_after)
        except (OSError, ValueError, IndexError):  # a vent table not written yet
            self.balance_error = None
            return "energy balance not available yet"
        if self.balance_error is None or abs(self.balance_error) <= self.criteria.energy_balance_tolerance:
            return None
        where = "over the averaged iterations" if averaged_after is not None else "at the last iteration"
        return (f"energy balance: enthalpy out differs from heat in by {100 * self.balance_error:+.1f}% {where} "
                f"(limit {100 * self.criteria.energy_balance_tolerance:g}%)")

    def uses_average(self, log: FoamLog) -> bool:
        """True when the run ended unconverged past the averaging start: its mean fields are used."""
        start = self.criteria.average_start(self.cap)
        return self.converged_at is None and start is not None and len(log.residuals) > start

    def record(self, log: FoamLog) -> ConvergenceRecord:
        """The convergence record of the finished run (time-averaged when :meth:`uses_average`)."""
        self._read_probes()
        final = log.final_residuals
        changes = self.monitor_changes() if self.monitors else {}
        if changes is not None:
            self.last_change = changes
        converged = self.converged_at is not None
        averaged, average_changes = 0, {}
        if converged:
            balance = self._balance_problem(None)  # again on the last iteration the solver wrote
            reason = f"residuals and monitor speeds settled at iteration {self.converged_at}"
            if balance is not None:  # the iterations the stop took moved it out
                converged, reason = False, f"{reason} but at the last iteration the {balance}"
            elif self.balance is not None:
                reason += (f", energy balance {100 * (self.balance_error or 0):+.2g}% "
                           f"(limit {100 * self.criteria.energy_balance_tolerance:g}%)")
        else:
            problems = _residual_excess(final, self.criteria)
            balance = self._balance_problem(None)
            if balance is not None:
                problems.append(balance)
            if changes is None:
                problems.append(f"fewer than {self.criteria.monitor_window} iterations of monitor speeds")
            else:
                problems += [f"monitor {m} |U| changed {100 * v:.2g}% over {self.criteria.monitor_window} iterations"
                             for m, v in changes.items() if v > self.criteria.monitor_change]
            what = "stop test disabled" if not self.criteria.enabled else f"iteration cap {self.cap} reached"
            reason = f"{what}: " + ("; ".join(problems) or "criteria met only at the cap")
            converged = self.criteria.enabled and not problems
        status = "converged" if converged else "not converged"
        if not converged and self.uses_average(log):
            start = self.criteria.average_start(self.cap)
            averaged = len(log.residuals) - start
            average_changes = self.average_changes(start) or {}
            limit = self.criteria.average_monitor_change
            moving = {m: v for m, v in average_changes.items() if v > limit}
            settled = bool(average_changes) and not moving or not self.monitors
            balance = self._balance_problem(start)
            status = "time-averaged" if settled and balance is None else "not converged"
            held = ", ".join(f"{m} {100 * v:.2g}%" for m, v in average_changes.items())
            reason = (f"time-averaged over iterations {start + 1}-{start + averaged} ({averaged}): steady SIMPLE did not "
                      f"settle ({reason}); |mean U| at the monitors over the two halves of the window differ by "
                      f"{held or 'n/a'} (limit {100 * limit:g}%)" + ("" if settled else ": the average has not settled"))
            if balance is not None:
                reason += f"; {balance}"
            elif self.balance is not None and self.balance_error is not None:
                reason += (f"; energy balance {100 * self.balance_error:+.2g}% over the averaged iterations "
                           f"(limit {100 * self.criteria.energy_balance_tolerance:g}%)")
        return ConvergenceRecord(
            converged=converged, iterations=len(log.residuals), iteration_cap=self.cap, reason=reason,
            final_residuals=final, tolerance=self.criteria.tolerance,
            pressure_tolerance=self.criteria.pressure_tolerance, monitor_change=self.last_change,
            monitor_change_limit=self.criteria.monitor_change, monitor_window=self.criteria.monitor_window,
            status=status, averaged_iterations=averaged, average_monitor_change=average_changes,
            average_monitor_change_limit=self.criteria.average_monitor_change if averaged else None)
