"""Single linkage: groups of items joined by a pairwise test (rows of chairs, rows of tables)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def single_linkage(count: int, linked: Callable[[int, int], bool]) -> np.ndarray:
    """Group label per item 0..count-1: items i < j with ``linked(i, j)`` share a group, and so do their
    chains. Labels run 0, 1, ... in the order of each group's first item."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if count == 0:
        return np.zeros(0, dtype=int)
    pairs = [(i, j) for i in range(count) for j in range(i + 1, count) if linked(i, j)]
    rows, cols = (np.array(side, dtype=int) for side in zip(*pairs)) if pairs else (np.zeros(0, int), np.zeros(0, int))
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(count, count))
    return connected_components(graph, directed=False)[1]
