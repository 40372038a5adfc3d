"""Measured IEA Annex 20 profiles (reference data, not code): U_x / U_in against y / H at x / H = 1 and 2.

The numbers are in ``annex20_lda.csv`` beside this module: the laser-Doppler measurements of Aalborg
University's 2D benchmark spreadsheet (Petersen and Nielsen; the case of Nielsen 1990), y from the
floor. The digitised figure of Nielsen (1990) in ../shared/data/annex20/profile_x1.0.csv agrees with
the LDA profile at x / H = 1 within 0.025 RMS (U_x / U_in).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

LDA_CSV = Path(__file__).with_name("annex20_lda.csv")


@cache
def _table() -> np.ndarray:
    """Rows (x / H, y / H from the floor, mean U_x / U_in, RMS U_x' / U_in)."""
    return np.loadtxt(LDA_CSV, delimiter=",", comments="#", skiprows=6)


def measured_stations() -> tuple[float, ...]:
    """The x / H of the measured profiles."""
    return tuple(float(x) for x in np.unique(_table()[:, 0]))


def measured_profile(station: float) -> tuple[np.ndarray, np.ndarray]:
    """(y_over_h ascending, mean ux_over_uin) of the measured profile at x / H = ``station``."""
    rows = _table()[np.isclose(_table()[:, 0], station)]
    if not len(rows):
        raise KeyError(f"no measured Annex 20 profile at x/H = {station} (measured: {measured_stations()})")
    rows = rows[np.argsort(rows[:, 1])]
    return rows[:, 1].copy(), rows[:, 2].copy()
