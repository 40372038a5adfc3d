"""`make bench`: run every benchmark module of the namespace package and print its figures.

A benchmark is a module named ``bench_*`` directly inside a ``roomflow`` package (a service,
``roomflow.<stage>.bench_*``) or one level below (``roomflow.core.bus.bench_bus``), found through
``pkgutil`` over ``roomflow.__path__`` (every source root of the PEP 420 namespace). Each has a
``main`` (``main(quick: bool = False)``, or ``main(argv)`` with its own argparse) that measures and
prints its figures (ratios against a baseline measured in the same run).
``python -m roomflow.core.bench [--quick] [NAME ...]`` runs them in turn.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import inspect
import logging
import pkgutil
import time
from pathlib import Path

import roomflow

ENTRY = "main"


def _package_paths(name: str) -> list[str]:
    spec = importlib.util.find_spec(name)
    return list(spec.submodule_search_locations or []) if spec is not None else []


def bench_modules() -> list[str]:
    """Every ``bench_*`` module of the roomflow packages (services and core), sorted; no bench module
    is imported to find them."""
    found: set[str] = set()
    for package in pkgutil.iter_modules(roomflow.__path__, "roomflow."):
        if not package.ispkg:
            continue
        for child in pkgutil.iter_modules(_package_paths(package.name), package.name + "."):
            leaf = child.name.rsplit(".", 1)[1]
            if leaf.startswith("bench_") and not child.ispkg:
                found.add(child.name)
            elif child.ispkg:
                found.update(grandchild.name for grandchild in pkgutil.iter_modules(_package_paths(child.name), child.name + ".")
                             if grandchild.name.rsplit(".", 1)[1].startswith("bench_") and not grandchild.ispkg)
    return sorted(found)


def defines_entry(module_name: str) -> bool:
    """True when the module's source defines a top-level ``main`` function (read, not imported)."""
    spec = importlib.util.find_spec(module_name)
    if spec is None or spec.origin is None:
        return False
    tree = ast.parse(Path(spec.origin).read_text())
    return any(isinstance(node, ast.FunctionDef) and node.name == ENTRY for node in tree.body)


def bench_parser(module: str, doc: str | None) -> argparse.ArgumentParser:
    """The command line of ``python -m MODULE`` for a bench module: its docstring's first line as the
    description and ``--quick``; a module adds its own arguments (``--help`` then describes, not runs)."""
    parser = argparse.ArgumentParser(prog=f"python -m {module}", description=(doc or "").strip().split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = bench_parser("roomflow.core.bench", "Run every benchmark module and print its figures.")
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
            entry = getattr(module, ENTRY)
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
