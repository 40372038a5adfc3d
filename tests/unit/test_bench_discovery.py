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
