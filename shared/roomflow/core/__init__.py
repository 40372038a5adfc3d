"""roomflow: one 360-degree video of a room -> editable, simulation-ready geometry and
OpenFOAM ventilation results.

This is the core package (folder ``shared/``): contracts, artifact store, stage registry,
runner, bus harness and geometry used by two or more stages. Each stage lives in its own
package under ``services/<stage>/`` and is importable as ``roomflow.<stage>``.
"""

__version__ = "0.1.0"
