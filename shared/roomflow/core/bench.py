"""`make bench`: run every service's benchmark module and print its figures.

Each service may have ``services/<stage>/bench_*.py`` with a ``main(quick: bool = False)``
function that measures and prints its figures (ratios against a baseline measured in the
same run). ``python -m roomflow.core.bench [--quick] [NAME ...]`` runs them in turn.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import logging
import time
from pathlib import Path

SERVICES = Path(__file__).resolve().parent.parent / "services"


CORE = Path(__file__).resolve().parent


def bench_modules() -> list[str]:
    """Benchmark modules of the services and of the core package (e.g. roomflow.core.bus.bench_bus)."""
    services = [f"roomflow.{path.parent.name}.{path.stem}" for path in SERVICES.glob("*/bench_*.py")]
    core = [f"roomflow.{path.parent.relative_to(CORE).as_posix().replace('/', '.')}.{path.stem}"
            for path in CORE.glob("*/bench_*.py")]
    return sorted(services + core)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roomflow.core.bench")
    parser.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    parser.add_argument("names", nargs="*", help="only modules whose name contains one of these")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    failures = 0
    for name in bench_modules():
        if args.names and not any(part in name for part in args.names):
            continue
        print(f"\n=== {name} ===", flush=True)
        started = time.monotonic()
        try:
            module = importlib.import_module(name)
            entry = getattr(module, "main")
            parameters = inspect.signature(entry).parameters
            if "quick" in parameters:
                entry(quick=args.quick)
            elif "argv" in parameters:
                entry([])  # its own argparse: defaults, not this command line
            else:
                entry()
        except Exception as error:  # noqa: BLE001 - one broken benchmark must not hide the others
            failures += 1
            print(f"{name} failed: {type(error).__name__}: {error}")
        print(f"({name}: {time.monotonic() - started:.1f} s)")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
