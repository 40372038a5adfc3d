"""Measured IEA Annex 20 profile (reference data, not code).

Source: Nielsen, P.V. (1990), "Specification of a two-dimensional test case", IEA Annex 20,
Research Item 1.45, Aalborg University: U_x / U_in against y / H at x / H = 1.0, digitized
from the published figure (approximate). Copied from the project's
../shared/data/annex20/profile_x1.0.csv (columns swapped here to y_over_h, ux_over_uin).
"""

from __future__ import annotations

import numpy as np

#: (y / H, U_x / U_in) at x / H = 1.0, from the ceiling down
MEASURED_X1: tuple[tuple[float, float], ...] = (
    (0.957, 0.822),
    (0.942, 0.775),
    (0.924, 0.713),
    (0.906, 0.625),
    (0.885, 0.502),
    (0.849, 0.342),
    (0.813, 0.251),
    (0.777, 0.164),
    (0.637, 0.073),
    (0.572, 0.044),
    (0.493, -0.036),
    (0.414, -0.073),
    (0.345, -0.098),
    (0.281, -0.116),
    (0.201, -0.127),
    (0.169, -0.131),
    (0.137, -0.131),
    (0.101, -0.131),
    (0.065, -0.127),
    (0.032, -0.116),
    (0.007, -0.109),
)


def measured_profile_x1() -> tuple[np.ndarray, np.ndarray]:
    """(y_over_h, ux_over_uin) arrays of the measured profile at x / H = 1.0, y ascending."""
    table = np.array(sorted(MEASURED_X1))
    return table[:, 0], table[:, 1]
