"""Progress reporting for long work: a tqdm bar locally, heartbeats for the bus worker."""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar

ItemT = TypeVar("ItemT")
log = logging.getLogger("roomflow.core.progress")


class Progress:
    """What a stage calls while it works. ``listener(fraction, message)`` gets every update
    (the bus worker uses it to log and to prove liveness); a tqdm bar draws on stderr when enabled.
    """

    def __init__(self, stage: str, show_bar: bool | None = None,
                 listener: Callable[[float, str], None] | None = None) -> None:
        self.stage = stage
        self.show_bar = sys.stderr.isatty() if show_bar is None else show_bar
        self.listener = listener
        self.last_update = time.monotonic()

    def report(self, fraction: float, message: str = "") -> None:
        """Overall progress of the stage, 0..1, with a short message (e.g. 'iteration 120/1000')."""
        self.last_update = time.monotonic()
        if self.listener is not None:
            self.listener(max(0.0, min(1.0, fraction)), message)
        log.debug("%s %.0f%% %s", self.stage, 100 * fraction, message)

    def track(self, items: Iterable[ItemT], total: int | None = None, desc: str = "") -> Iterator[ItemT]:
        """Iterate with a progress bar (when shown) and reports."""
        if total is None:
            try:
                total = len(items)  # type: ignore[arg-type]
            except TypeError:
                total = None
        bar = None
        if self.show_bar:
            from tqdm import tqdm

            bar = tqdm(total=total, desc=f"{self.stage}: {desc}".rstrip(": "), leave=False, file=sys.stderr,
                       dynamic_ncols=True)
        try:
            for index, item in enumerate(items):
                yield item
                if bar is not None:
                    bar.update(1)
                if total:
                    self.report((index + 1) / total, f"{desc} {index + 1}/{total}")
        finally:
            if bar is not None:
                bar.close()
