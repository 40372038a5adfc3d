"""Synthetic solve ``results`` folders with known answers (for tests of metrics and reports).

The volume average follows the implicit-Euler discretisation of a well-mixed room,
<C>_{n+1} = <C>_n / (1 + dt / tau_n), and the total outlet flux is Q <C>_{n+1} at the step end,
so V (<C>(0) - <C>(T)) equals the step-end flux integral exactly: a consistent fixture closes
to round-off. Monitors decay as exp(-t / tau_m) (analytic) with their own time constants.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def write_results_folder(folder: Path, *, configuration: str = "empty", volume_m3: float = 60.0,
                         supply_flow_m3s: float = 0.2, monitor_time_constants_s: dict[str, float] | None = None,
                         dt_s: float = 1.0, end_time_s: float = 900.0, flux_scale: float = 1.0,
                         slices: bool = True, flux_from_zero: bool = False) -> Path:
    """Write case_info.json and the CSVs; ``flux_scale`` != 1 makes the mass balance inconsistent;
    ``flux_from_zero`` adds an outlet-flux row at t = 0 (Q x C = Q) as the solve stage writes it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tau_n = volume_m3 / supply_flow_m3s
    monitors = monitor_time_constants_s or {"m1": tau_n}
    steps = int(round(end_time_s / dt_s))
    times = dt_s * np.arange(steps + 1)
    mean = (1.0 + dt_s / tau_n) ** -np.arange(steps + 1)
    info = {"configuration": configuration, "volume_m3": volume_m3, "supply_flow_m3s": supply_flow_m3s,
            "cells": 1234, "monitors": {m: [1.0 + i, 1.0, 1.1] for i, m in enumerate(monitors)},
            "turbulence_model": "kEpsilon", "simple_iterations": 1000, "final_residuals": {"p": 1e-4},
            "scalar_dt_s": dt_s, "scalar_end_time_s": end_time_s,
            "ranks": 1, "exhaust_patches": ["exhaust_a", "exhaust_b"], "supply_patches": ["supply_a"]}
    (folder / "case_info.json").write_text(json.dumps(info, indent=1))
    probes = np.column_stack([times] + [np.exp(-times / tau) for tau in monitors.values()])
    np.savetxt(folder / "probes.csv", probes, delimiter=",", header=",".join(["time_s", *monitors]), comments="")
    np.savetxt(folder / "volume_average.csv", np.column_stack([times, mean]), delimiter=",",
               header="time_s,C_mean", comments="")
    first = 0 if flux_from_zero else 1
    total = flux_scale * supply_flow_m3s * mean[first:]
    flux = np.column_stack([times[first:], 0.4 * total, 0.6 * total, total])
    np.savetxt(folder / "outlet_flux.csv", flux, delimiter=",", header="time_s,exhaust_a,exhaust_b,total",
               comments="")
    if slices:
        a, b = np.meshgrid(np.linspace(0, 4, 12), np.linspace(0, 3, 9))
        a, b = a.ravel(), b.ravel()
        speed = 0.1 + 0.05 * np.sin(a) * np.cos(b)
        horizontal = np.column_stack([a, b, np.full_like(a, 1.1), speed, 0 * a, 0 * a])
        vertical = np.column_stack([a, np.full_like(a, 1.5), b * 0.9, 0 * a, 0 * a, -speed])
        for name, table in (("horizontal", horizontal), ("vertical", vertical)):
            np.savetxt(folder / f"slice_{name}.csv", table, delimiter=",", header="x,y,z,Ux,Uy,Uz", comments="")
    (folder / "residuals.csv").write_text("iteration,p,Ux\n1,1,1\n2,0.1,0.1\n")
    return folder
