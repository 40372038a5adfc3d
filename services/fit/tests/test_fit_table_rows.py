"""A table whose top the cloud holds only as strips is completed from its row (roomflow.fit.table_rows)."""

import numpy as np

from roomflow.core.contracts.scene import RoomShell
from roomflow.fit.fragments import Fragment
from roomflow.fit.instances_io import CategoryInstances

LENGTH, WIDTH, HEIGHT = 1.1, 0.5, 0.74
ROWS = {2.0: (0.8, 2.2, 3.6), 3.35: (0.8, 2.2, 3.6)}  # y of each row: x of its tables


def _table_points(x: float, y: float, rng) -> np.ndarray:
    top = rng.uniform([x - LENGTH / 2, y - WIDTH / 2, HEIGHT - 0.02], [x + LENGTH / 2, y + WIDTH / 2, HEIGHT],
                      size=(3000, 3))
    legs = [rng.uniform([lx - 0.02, ly - 0.02, 0.05], [lx + 0.02, ly + 0.02, HEIGHT - 0.02], size=(150, 3))
            for lx in (x - LENGTH / 2 + 0.05, x + LENGTH / 2 - 0.05) for ly in (y - WIDTH / 2 + 0.05, y + WIDTH / 2 - 0.05)]
    return np.vstack([top, *legs])


def _strip(x0: float, x1: float, y0: float, y1: float, z: float, rng, n: int = 150) -> np.ndarray:
    return rng.uniform([x0, y0, z - 0.015], [x1, y1, z + 0.015], size=(n, 3))


def _fragments() -> tuple[list[Fragment], tuple[float, float]]:
    """Both rows whole except the table at (0.8, 3.35), seen as two strips 25 cm apart (its front and
    back edges, 40 and 30 cm long), plus strips that are no table: a seat-height strip in a free slot at
    the end of the first row, a table-height strip beside the rows, a strip on a whole table."""
    rng = np.random.default_rng(3)
    groups = [_table_points(x, y, rng) for y, xs in ROWS.items() for x in xs if (x, y) != (0.8, 3.35)]
    groups += [_strip(0.3, 0.7, 3.12, 3.17, HEIGHT - 0.01, rng), _strip(0.95, 1.25, 3.52, 3.57, HEIGHT - 0.01, rng)]
    groups += [_strip(4.6, 5.1, 1.9, 1.95, 0.45, rng), _strip(2.0, 2.5, 5.0, 5.05, HEIGHT - 0.01, rng),
               _strip(2.0, 2.4, 2.05, 2.1, HEIGHT - 0.01, rng)]
    return [Fragment(p, np.zeros((len(p), 3), np.uint8), [k]) for k, p in enumerate(groups)], (0.8, 3.35)


def _tables(params):
    from roomflow.fit.fit_scene import fit_scene

    fragments, missing = _fragments()
    scene, report = fit_scene({"table": CategoryInstances("table", fragments, 0.01)},
                              RoomShell(size=(6.0, 6.0, 2.8)), params)
    return [o for o in scene.objects if o.category == "table"], missing, report


def test_strips_of_a_top_in_line_with_a_row_become_its_table_and_nothing_else_does():
    from roomflow.fit.fit_scene import FitParams

    tables, (x, y), report = _tables(FitParams())
    assert len(tables) == 6 and report.steps["table_from_row"] == 1
    completed = [t for t in tables if "from_row" in t.flags]
    assert len(completed) == 1
    table = completed[0]
    assert np.hypot(table.pose.position[0] - x, table.pose.position[1] - y) < 0.05
    assert abs((table.pose.yaw_deg + 90) % 180 - 90) < 3
    assert np.allclose(table.size, (LENGTH, WIDTH, HEIGHT), atol=0.03)
    assert "low_confidence" in table.flags
    off, _, _ = _tables(FitParams(tables_from_rows=False))  # fit v19: the strips were dropped as undersized
    assert len(off) == 5


def test_best_window_centres_on_the_densest_stretch():
    from roomflow.fit.table_rows import best_window

    values = np.concatenate([np.linspace(0.0, 0.2, 50), np.linspace(0.3, 0.5, 50), [2.0]])
    assert abs(best_window(values, 0.5) - 0.25) < 0.02
