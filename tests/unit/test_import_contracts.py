"""The boundary rules of docs/architecture.md, as import-linter contracts (pyproject.toml).

The tree keeps every contract, and each contract bites: in a throwaway copy of the source roots,
one injected import per rule makes exactly that contract fail, naming the injected line. No
contract ignores an import, and only bench modules (developer tools of `make bench`) may import
roomflow.testing.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LINT = Path(sys.executable).parent / "lint-imports"

#: contract name (start) -> (module file to inject into, the import line, the edge it must report)
INJECTIONS = {
    "A stage never imports another stage": (
        "services/fit/roomflow/fit/stage.py", "import roomflow.mesh.stage", "roomflow.fit.stage -> roomflow.mesh.stage"),
    "The core names no stage": (
        "shared/roomflow/core/hashing.py", "import roomflow.sfm.stage", "roomflow.core.hashing -> roomflow.sfm.stage"),
    "Product code never imports the test helpers": (
        "services/instance/roomflow/instance/stage.py", "import roomflow.testing.boxscene",
        "roomflow.instance.stage -> roomflow.testing.boxscene"),
    "Applications (run workflow, editor, orchestrator, fleet) compose stages by name": (
        "services/fleet/roomflow/fleet/ashrae.py", "import roomflow.synth.spec",
        "roomflow.fleet.ashrae -> roomflow.synth.spec"),
    "Stages never import an application": (
        "services/mesh/roomflow/mesh/stage.py", "import roomflow.workflow.run", "roomflow.mesh.stage -> roomflow.workflow.run"),
    "Applications independent": (
        "services/fleet/roomflow/fleet/report.py", "import roomflow.orchestrator.engine",
        "roomflow.fleet.report -> roomflow.orchestrator.engine"),
    "Only the bus adapter talks NATS": (
        "services/lift/roomflow/lift/stage.py", "import nats", "roomflow.lift.stage -> nats"),
}


def lint(root: Path, extra_paths: list[Path] | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if extra_paths:  # PYTHONPATH comes before the venv's source .pth: the copy's modules win
        env["PYTHONPATH"] = os.pathsep.join(str(p) for p in extra_paths)
    return subprocess.run([str(LINT), "--no-cache"], cwd=root, capture_output=True, text=True, env=env, timeout=120)


def _contract_lines(output: str) -> dict[str, str]:
    """contract name start -> 'KEPT' | 'BROKEN' from the summary lines."""
    found = {}
    text = " ".join(output.split())
    for name in INJECTIONS:
        index = text.find(name)
        assert index >= 0, f"contract {name!r} not in the lint output"
        tail = text[index:index + 200]
        found[name] = "BROKEN" if tail.find("BROKEN") != -1 and (tail.find("KEPT") == -1 or tail.find("BROKEN") < tail.find("KEPT")) else "KEPT"
    return found


def test_the_tree_keeps_every_contract():
    result = lint(ROOT)
    assert result.returncode == 0, result.stdout[-4000:]


def test_no_contract_ignores_an_import_and_only_benches_may_use_the_test_helpers():
    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
    assert [c["name"] for c in contracts if c.get("ignored_imports")] == []
    helpers = [c for c in contracts if "roomflow.testing" in c.get("protected_modules", [])]
    assert len(helpers) == 1 and helpers[0]["type"] == "protected"
    for module in helpers[0]["allowed_importers"]:
        assert re.fullmatch(r"roomflow\.[a-z]+\.bench_[a-z_]+", module), f"{module} is not a bench module"
        assert importlib.util.find_spec(module) is not None, f"{module} does not exist"


def test_each_contract_fails_on_an_injected_violation(tmp_path):
    copy = tmp_path / "tree"
    for path in [*ROOT.glob("shared/roomflow/**/*.py"), *ROOT.glob("services/*/roomflow/**/*.py")]:
        target = copy / path.relative_to(ROOT)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target)
    shutil.copy2(ROOT / "pyproject.toml", copy / "pyproject.toml")
    source_roots = [copy / "shared", *sorted(p.parent.parent for p in copy.glob("services/*/roomflow/*/"))]
    source_roots = list(dict.fromkeys(source_roots))
    baseline = lint(copy, source_roots).stdout
    for contract, (module, line, edge) in INJECTIONS.items():
        assert edge not in baseline, f"{edge} already in the tree"
        path = copy / module
        path.write_text(path.read_text() + f"\n{line}  # injected by the test\n")
    injected = lint(copy, source_roots)
    assert injected.returncode != 0
    states = _contract_lines(injected.stdout)
    for contract, (_, _, edge) in INJECTIONS.items():
        assert states[contract] == "BROKEN", contract
        assert edge in injected.stdout, f"{contract}: {edge} not reported"
