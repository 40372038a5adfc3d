"""Reading the solve stage's ``results`` folder (case_info.json + CSV time series and slices).

Layout: ``case_info.json``; ``probes.csv`` (time_s,<monitor id>,...), ``volume_average.csv``
(time_s,C_mean), ``outlet_flux.csv`` (time_s,<exhaust id>,...,total; m^3/s x C),
``slice_horizontal.csv`` / ``slice_vertical.csv`` (x,y,z,Ux,Uy,Uz; m, m/s).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from roomflow.core.contracts.metrics import ConvergenceRecord
from roomflow.core.errors import InputError


class CaseInfo(BaseModel):
    """case_info.json: what the solve stage ran (only the fields metrics needs are required)."""

    model_config = ConfigDict(extra="allow")

    configuration: str
    volume_m3: float = Field(gt=0)
    supply_flow_m3s: float = Field(gt=0)
    cells: int | None = None
    monitors: dict[str, tuple[float, float, float]] = Field(default_factory=dict)
    turbulence_model: str | None = None
    scalar_dt_s: float | None = None
    scalar_end_time_s: float | None = None
    exhaust_patches: list[str] = Field(default_factory=list)
    supply_patches: list[str] = Field(default_factory=list)
    vents: list[dict] = Field(default_factory=list, description="per vent: design/imposed flow, nominal/meshed area")
    convergence: ConvergenceRecord | None = None
    age_field: dict | None = Field(default=None, description="steady age field: monitors_s, volume_average_s")
    physics: str = Field(default="isothermal", description="isothermal | thermal")
    energy_balance: dict | None = None
    scalar_steps: str = Field(default="fixed", description="fixed | adaptive (one probe sample per solver step either way)")
    scalar_time_scheme: str = Field(default="Euler", description="Euler (fixed step) | backward (adaptive step)")


@dataclass
class Table:
    """A CSV table: header names and a 2-D float array (rows x columns)."""

    columns: list[str]
    values: np.ndarray

    def column(self, name: str) -> np.ndarray:
        return self.values[:, self.columns.index(name)]


@dataclass
class SolveResults:
    folder: Path
    info: CaseInfo
    probes: Table
    volume_average: Table
    outlet_flux: Table
    slices: dict[str, Table]  # 'horizontal' / 'vertical' -> x,y,z,Ux,Uy,Uz (absent or empty ones left out)
    notes: list[str] = field(default_factory=list)  # what was left out, for the report's warnings


def read_table(path: Path, required: list[str], what: str, min_rows: int = 2) -> Table:
    """A numeric CSV with a header row; the error names the file and what is missing."""
    if not path.is_file():
        raise InputError(f"{what}: {path.name} is missing in {path.parent}",
                         hint="give the metrics stage the solve stage's whole results folder")
    with path.open(newline="") as handle:
        header = [name.strip() for name in next(csv.reader(handle), [])]
    missing = [name for name in required if name not in header]
    if missing:
        raise InputError(f"{what}: {path.name} has no column {missing[0]!r} (columns: {', '.join(header)})",
                         hint="re-run the solve stage; the results layout is time_s first, one column per series")
    if not path.read_text().strip().partition("\n")[2].strip():
        values = np.empty((0, len(header)))
    else:
        try:
            values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        except ValueError as error:
            raise InputError(f"{what}: {path.name} has a non-numeric value ({error})",
                             hint="re-run the solve stage; a diverged run can write NaN or garbage") from error
    if values.shape[0] < min_rows or values.shape[1] != len(header):
        raise InputError(f"{what}: {path.name} has {values.shape[0]} rows of {values.shape[1]} values "
                         f"for {len(header)} columns", hint="the scalar run needs at least two samples")
    if not np.all(np.isfinite(values)):
        raise InputError(f"{what}: {path.name} contains NaN or infinite values",
                         hint="the solve diverged: check the solve step's logs output")
    if "time_s" in header and np.any(np.diff(values[:, header.index("time_s")]) <= 0):
        raise InputError(f"{what}: {path.name} times are not increasing", hint="re-run the solve stage")
    return Table(header, values)


def load_results(folder: Path, name: str) -> SolveResults:
    """Read one results folder (``name`` is the input name, e.g. 'results:chairs', for messages)."""
    folder = Path(folder)
    info_path = folder / "case_info.json"
    if not info_path.is_file():
        raise InputError(f"{name}: no case_info.json in {folder}", hint="pass the solve stage's `results` output")
    try:
        info = CaseInfo.model_validate(json.loads(info_path.read_text()))
    except (ValidationError, json.JSONDecodeError) as error:
        raise InputError(f"{name}: case_info.json is invalid: {error}", hint="re-run the solve stage") from error
    probes = read_table(folder / "probes.csv", ["time_s"], name)
    volume = read_table(folder / "volume_average.csv", ["time_s", "C_mean"], name)
    flux = read_table(folder / "outlet_flux.csv", ["time_s", "total"], name)
    if len(probes.columns) < 2:
        raise InputError(f"{name}: probes.csv has no monitor columns", hint="the scene needs at least one monitor")
    slices, notes = {}, []
    for plane in ("horizontal", "vertical"):
        path = folder / f"slice_{plane}.csv"
        table = read_table(path, ["x", "y", "z", "Ux", "Uy", "Uz"], name, min_rows=0) if path.is_file() else None
        if table is None or len(table.values) < 3:
            notes.append(f"slice_{plane}.csv is {'missing' if table is None else 'empty'}: no {plane} slice plot")
        else:
            slices[plane] = table
    return SolveResults(folder, info, probes, volume, flux, slices, notes)
