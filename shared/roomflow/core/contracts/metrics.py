"""The metrics document (metrics.json): clearance and ventilation figures per configuration and monitor.

Times in seconds, volumes in m^3, flows in m^3/s, concentrations normalised (C* = C / C0, C0 = 1 at
t = 0). ``None`` (shown as "-") means a threshold was not reached inside the simulated window, or a
figure cannot be formed from the data given (e.g. no decay left to extrapolate a tail from).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

METRICS_SCHEMA_VERSION = 1


class DecayMetrics(BaseModel):
    """METHOD.md step 17 on one decay curve C*(t), plus its local mean age of air."""

    t50_s: float | None = Field(description="first time C* <= 0.5, linear interpolation between samples, s")
    t80_s: float | None = Field(description="first sampled time C* < 0.2 (no interpolation), s")
    t90_s: float | None = Field(description="first sampled time C* < 0.1 (no interpolation), s")
    auc_s: float = Field(description="trapezoid integral of C* over the simulated window, s")
    c_star_end: float = Field(description="C* at the window end T")
    window_s: float = Field(description="simulated window T, s")
    tail_decay_rate_per_s: float | None = Field(
        default=None, description="rate lambda of the exponential fitted to the curve's last samples, 1/s")
    tail_auc_s: float | None = Field(
        default=None, description="extrapolated integral beyond T: C*(T) / lambda, s")
    mean_age_s: float | None = Field(
        default=None, description="mean age of air = integral of C* from 0 to infinity (AUC + tail), s")
    local_air_change_index: float | None = Field(
        default=None, description="nominal time constant / local mean age (1 = fully mixed)")


class ConvergenceRecord(BaseModel):
    """How the steady SIMPLE solve ended (see roomflow.solve.convergence for the criteria)."""

    converged: bool
    iterations: int = Field(description="SIMPLE iterations run")
    iteration_cap: int
    reason: str
    final_residuals: dict[str, float] = Field(description="initial residual of the last iteration per field")
    tolerance: float = Field(description="initial-residual tolerance of U, k, epsilon/omega")
    pressure_tolerance: float = Field(description="initial-residual tolerance of p")
    monitor_change: dict[str, float] = Field(
        default_factory=dict, description="(max - min) / |U| of each monitor's speed over the last window")
    monitor_change_limit: float
    monitor_window: int = Field(description="iterations of the monitor window")
    status: Literal["converged", "time-averaged", "not converged"] | None = Field(
        default=None, description="converged: the residual and monitor tests held; time-averaged: SIMPLE did not "
                                  "settle, the fields used are the mean over the last averaged_iterations iterations "
                                  "and their monitor speeds held still (average_monitor_change); None: older record, "
                                  "read ``converged``")
    averaged_iterations: int = Field(default=0, description="iterations averaged into the fields used (0: the last one)")
    average_monitor_change: dict[str, float] = Field(
        default_factory=dict, description="difference of each monitor's |mean U| over the two halves of the "
                                          "averaging window, over |mean U| of the whole window")
    average_monitor_change_limit: float | None = Field(default=None, description="allowed average_monitor_change")

    @property
    def verdict(self) -> str:
        """converged | time-averaged | not converged (older records: from ``converged``)."""
        return self.status or ("converged" if self.converged else "not converged")


class VentFlow(BaseModel):
    """Design against imposed flow and nominal against meshed area of one vent patch."""

    id: str
    kind: str = Field(description="supply | exhaust")
    design_flow_m3s: float | None = Field(description="scene flow (L/s / 1000, or -velocity_z x nominal area); "
                                                      "exhausts: None unless the scene gives one")
    imposed_flow_m3s: float = Field(description="|sum of phi| through the patch at the last iteration, m^3/s")
    nominal_area_m2: float
    meshed_area_m2: float | None = Field(description="area of the faces the mesh cut, m^2")
    area_difference: float | None = Field(description="meshed / nominal area - 1")
    flow_error: float | None = Field(description="imposed / design flow - 1")
    flow_ok: bool | None = Field(description="|flow_error| <= the 1 % flow check (None: no design flow)")


FLOW_TOLERANCE = 0.01
AREA_WARNING = 0.20


class MonitorMetrics(DecayMetrics):
    monitor_id: str
    position: tuple[float, float, float] | None = Field(default=None, description="room frame, m")
    label: str = ""
    age_field_s: float | None = Field(default=None, description="steady local mean age of air from the age field, s")
    age_field_difference: float | None = Field(
        default=None, description="age field / decay-curve mean age - 1 (the two are the same quantity)")


AGE_TOLERANCE = 0.05


class MassBalance(BaseModel):
    """Scalar mass balance: contaminant that left the volume against what crossed the exhausts."""

    removed_from_volume_m3: float = Field(description="V (<C>(0) - <C>(T)), m^3 x C")
    outlet_outflow_m3: float = Field(description="time integral of the total outlet flux of C, m^3 x C")
    closure_error: float = Field(description="(outflow - removed) / removed, signed fraction")
    tolerance: float = Field(description="allowed |closure_error|")
    closes: bool
    integration: str = Field(description="rule used for the flux time integral")


class ConfigurationMetrics(BaseModel):
    configuration: str
    volume_m3: float
    supply_flow_m3s: float
    nominal_time_constant_s: float = Field(description="tau_n = V / Q, s")
    air_changes_per_hour: float = Field(description="3600 Q / V, 1/h")
    cells: int | None = None
    turbulence_model: str | None = None
    monitors: list[MonitorMetrics]
    volume_average: DecayMetrics = Field(description="the same figures on the volume-average <C*>(t)")
    room_mean_age_s: float | None = Field(description="<tau> = integral of <C*> dt to infinity, s")
    air_change_efficiency: float | None = Field(description="tau_n / (2 <tau>): 0.5 fully mixed, 1 piston flow")
    contaminant_removal_effectiveness: float | None = Field(
        description="integral of C_outlet over the integral of <C> in the window (C_outlet = flux / Q)")
    contaminant_removal_effectiveness_end: float | None = Field(
        description="C_outlet(T) / <C>(T): the late-time (asymptotic) ratio")
    well_mixed_t50_s: float = Field(description="ln 2 x V / Q: t50 of a perfectly mixed room, s")
    mass_balance: MassBalance
    design_supply_flow_m3s: float | None = Field(default=None, description="sum of the supplies' design flows, m^3/s")
    vents: list[VentFlow] = Field(default_factory=list)
    flow_ok: bool | None = Field(default=None, description="every supply within 1 % of its design flow and the exhausts "
                                                           "carrying the supply within 1 %")
    convergence: ConvergenceRecord | None = None
    room_age_field_s: float | None = Field(default=None, description="volume average of the age field, s (= <tau>)")
    physics: str = Field(default="isothermal", description="isothermal | thermal (buoyant Boussinesq)")
    energy_balance: dict | None = Field(default=None, description="thermal runs: heat_in_w, enthalpy_out_w, "
                                                                  "closure_error, supply/exhaust temperature (C)")
    gci_t50: float | None = Field(default=None, description="Roache GCI (fine grid) of the room-average t50 for the "
                                                            "mesh preset used; None: none computed")
    warnings: list[str] = Field(default_factory=list)


class WhatIfRow(BaseModel):
    """One line of the what-if table (one configuration x one monitor; 'volume' for the room average)."""

    configuration: str
    monitor_id: str
    t50_s: float | None
    t80_s: float | None
    t90_s: float | None
    auc_s: float
    c_star_end: float
    mean_age_s: float | None
    air_changes_per_hour: float
    physics: str = Field(default="isothermal", description="isothermal | thermal")
    t50_change_vs_baseline: float | None = Field(
        default=None, description="t50 / t50 of the baseline configuration at the same monitor - 1")


class MetricsReport(BaseModel):
    """metrics.json: everything for machines; the HTML report shows the same figures."""

    schema_version: int = METRICS_SCHEMA_VERSION
    tail_method: str = Field(description="how the truncated tail of the mean-age integrals is handled")
    baseline_configuration: str | None
    configurations: dict[str, ConfigurationMetrics]
    what_if: list[WhatIfRow]
    mass_balance_ok: bool = Field(description="every run's scalar mass balance closes within tolerance")
    failures: list[str] = Field(default_factory=list, description="loud problems: failed closures etc.")
