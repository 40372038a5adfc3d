"""`make bench` finds every benchmark module of the namespace layout, and each has the entry it calls."""

from __future__ import annotations

from roomflow.core.bench import ENTRY, bench_modules, defines_entry


def test_bench_discovery_finds_service_and_core_benchmarks():
    names = bench_modules()
    # services live in separate source roots of the roomflow namespace; the core one is one level deeper
    assert {"roomflow.mesh.bench_mesh", "roomflow.metrics.bench_metrics", "roomflow.solve.bench_annex20",
            "roomflow.solve.bench_cfd", "roomflow.workflow.bench_demo", "roomflow.core.bus.bench_bus"} <= set(names)
    assert all(name.rsplit(".", 1)[1].startswith("bench_") for name in names)


def test_every_bench_module_has_its_entry():
    missing = [name for name in bench_modules() if not defines_entry(name)]
    assert missing == [], f"bench modules without a top-level {ENTRY}(): {missing}"



def _main_block_and_entry(name: str) -> tuple[str, bool]:
    """(source of the module's ``if __name__ == "__main__"`` block, whether its main takes argv)."""
    import ast
    import importlib.util
    from pathlib import Path

    tree = ast.parse(Path(importlib.util.find_spec(name).origin).read_text())
    block = next((node for node in tree.body if isinstance(node, ast.If) and "__main__" in ast.unparse(node.test)), None)
    entry = next(node for node in tree.body if isinstance(node, ast.FunctionDef) and node.name == ENTRY)
    return ("" if block is None else ast.unparse(block)), any(a.arg == "argv" for a in entry.args.args)


def test_every_bench_module_runs_as_a_command_that_parses_its_arguments():
    """`python -m roomflow.X.bench_Y --help` describes the benchmark instead of running it (or failing on
    float('--help')): its __main__ block builds a parser, or hands argv to a main with its own argparse."""
    lacking = []
    for name in bench_modules():
        block, takes_argv = _main_block_and_entry(name)
        if not block or not (takes_argv or "bench_parser(" in block or "ArgumentParser(" in block):
            lacking.append(name)
    assert lacking == [], f"bench modules without a __main__ that parses its arguments: {lacking}"


def test_help_describes_a_benchmark_instead_of_running_it():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "roomflow.lift.bench_lift", "--help"], capture_output=True,
                          text=True, timeout=60)  # before: ran the 10 M-point benchmark
    assert done.returncode == 0 and done.stdout.startswith("usage: python -m roomflow.lift.bench_lift"), done.stdout
