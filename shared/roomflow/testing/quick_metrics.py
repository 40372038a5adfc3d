"""The real metrics stage without its pictures, for bus tests on a busy machine.

Importing this module re-registers ``metrics`` (version ``<real>+noplots``, the same params,
inputs and outputs) as the real stage function with ``plot_run`` drawing nothing: every figure
in metrics.json is computed by the real code; plots/ is empty and report.html has no pictures.

    python -m roomflow.core.bus.pool metrics --preload roomflow.testing.quick_metrics ...
"""

from __future__ import annotations

from pathlib import Path

import roomflow.metrics.stage as _metrics_module
from roomflow.core.stages import get_stage, stage

_real = get_stage("metrics")


@stage("metrics", version=f"{_real.version}+noplots", params=_real.params_model, inputs=_real.inputs,
       outputs=_real.outputs, optional_inputs=tuple(_real.optional_inputs), resources=_real.resources)
def metrics_without_plots(ctx, params):
    """The real metrics stage with plotting switched off."""
    def no_plots(results, run, folder: Path, ranges=None) -> list:
        Path(folder).mkdir(parents=True, exist_ok=True)
        return []

    _metrics_module.plot_run = no_plots
    return _real.func(ctx, params)
