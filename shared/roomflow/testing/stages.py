"""Call a stage function directly, without the runner or a store (tests, benches of one stage).

Params are validated by the stage's own model (strict: an unknown key fails), outputs are the
paths the stage returns, under ``work``. To exercise caching, storing and materialising as well,
use roomflow.core.local_run.run_stage_locally instead.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

from roomflow.core.progress import Progress
from roomflow.core.stages import StageContext, get_stage


def stage_context(stage: str, inputs: dict[str, Path], work_dir: Path,
                  listener: Callable[[float, str], Any] | None = None) -> StageContext:
    """A StageContext for stage ``stage`` with ``inputs``, working in ``work_dir`` (created); no progress bar."""
    work_dir = Path(work_dir)
    work_dir.mkdir(parents=True, exist_ok=True)
    return StageContext(stage=stage, inputs=inputs, work_dir=work_dir,
                        progress=Progress(stage, show_bar=False, listener=listener),
                        log=logging.getLogger(f"roomflow.{stage}"))


def run_stage(name: str, inputs: dict[str, Path], work: Path, listener: Callable[[float, str], Any] | None = None,
              **params: Any) -> dict[str, Path]:
    """Run registered stage ``name`` on ``inputs`` with ``params`` (keyword per field); its output paths."""
    spec = get_stage(name)
    return spec.func(stage_context(name, inputs, work, listener), spec.params_model(**params))
