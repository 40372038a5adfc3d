"""Only roomflow.core.bus talks to NATS and only the S3 adapter to minio: stages stay transport-free."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CORE = ROOT / "shared" / "roomflow" / "core"
ALLOWED = {"nats": {CORE / "bus"}, "minio": {CORE / "store" / "s3.py"}}


def _imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            roots |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots


def _allowed(path: Path, library: str) -> bool:
    return any(path == place or place in path.parents for place in ALLOWED[library])


def test_no_stage_or_core_module_imports_nats_or_minio():
    offenders = []
    sources = [p for p in (ROOT / "shared").rglob("*.py")] + [
        p for p in (ROOT / "services").rglob("*.py") if "tests" not in p.parts]
    assert any(p.name == "worker.py" for p in sources) and any(p.name == "stage.py" for p in sources)
    for path in sources:
        for library in ALLOWED:
            if library in _imported_roots(path) and not _allowed(path, library):
                offenders.append(f"{path.relative_to(ROOT)} imports {library}")
    assert not offenders, offenders


def test_the_check_sees_imports_inside_functions(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    import nats.js\n    from minio import Minio\n")
    assert {"nats", "minio"} <= _imported_roots(probe)
