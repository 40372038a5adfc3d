"""``roomflow export RUN --out DIR``: every solved configuration of a run as a plain OpenFOAM case.

RUN is a run's output folder (``roomflow run``, ``whatif``, ``validate ...``: ``manifest.json`` and
``store/`` inside). For each ``solve`` step the meshed case it read (the mesh stage's ``case``),
the dictionaries it ran (``results/setup``: system/, constant/ without the mesh, 0/) and the fields
it saved (``results/fields``: U, p, nut, k, epsilon/omega and the age of air, gzipped, which
OpenFOAM and ParaView read as they are) become ``DIR/<configuration>/`` with the solved time folder
and an empty ``<configuration>.foam`` for ParaView's reader: a case simpleFoam re-runs as it is.
"""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

from roomflow.core.errors import InputError

log = logging.getLogger(__name__)


def export_run(run_dir: Path, out_dir: Path) -> list[Path]:
    """Write one case folder per solved configuration of the run in ``run_dir``; their paths."""
    from roomflow.core.runner import RunManifest
    from roomflow.core.store import open_store

    run_dir, out_dir = Path(run_dir), Path(out_dir)
    manifest_path = run_dir / "manifest.json"
    if not manifest_path.is_file():
        raise InputError(f"export: {run_dir} has no manifest.json",
                         hint="pass the --out folder of a `roomflow run`, `whatif` or `validate` command")
    manifest = RunManifest.model_validate_json(manifest_path.read_text())
    store = open_store(run_dir / "store" if (run_dir / "store").is_dir() else manifest.store)
    solves = [record for record in manifest.steps if record.stage == "solve" and record.result.ok]
    if not solves:
        raise InputError(f"export: the run in {run_dir} solved no configuration", hint="run it up to solve first")
    staged = []
    for record in solves:
        results = Path(store.materialize(manifest.output(record.step, "results"), out_dir / ".export_tmp" / record.step))
        if not (results / "fields").is_dir():
            raise InputError(f"export: {record.step} kept no solved fields (a solve stage before v3)",
                             hint="re-run it: the solve stage now keeps its fields in results/fields")
        staged.append((record, results, json.loads((results / "case_info.json").read_text())["configuration"]))
    names = [configuration for _, _, configuration in staged]
    written = []
    for record, results, configuration in staged:
        fields = results / "fields"
        name = configuration if names.count(configuration) == 1 else record.step  # e.g. validate mesh: one per mesh
        case = out_dir / name
        if case.exists():
            shutil.rmtree(case)
        store.materialize(record.job.inputs["case"], case)
        setup = results / "setup"
        if setup.is_dir():  # the solve's own dictionaries replace the mesh stage's (solve v8 on)
            shutil.copytree(setup, case, dirs_exist_ok=True)
        else:
            log.warning("export: %s (a solve before v8) kept no dictionaries: %s has the mesh stage's system/ and "
                        "no constant/*Properties; re-run the solve for a case simpleFoam re-runs", record.step, case)
        for path in case.rglob("*"):
            if path.is_file():
                path.chmod(0o644)
            elif path.is_dir():
                path.chmod(0o755)
        time_dir = case / (fields / "time").read_text().strip()
        time_dir.mkdir(parents=True, exist_ok=True)
        for field in fields.glob("*.gz"):
            shutil.copyfile(field, time_dir / field.name)
        (case / f"{name}.foam").write_text("")
        written.append(case)
    shutil.rmtree(out_dir / ".export_tmp", ignore_errors=True)
    return written


def cmd_export(args) -> int:
    cases = export_run(Path(args.run), Path(args.out))
    for case in cases:
        print(f"  {case}  (open {case / (case.name + '.foam')} in ParaView)")
    return 0


def register(commands) -> None:
    """Entry point ``export`` of group ``roomflow.commands``."""
    parser = commands.add_parser("export", help="a run's solved configurations as plain OpenFOAM cases (.foam files)")
    parser.add_argument("run", help="a run's output folder (manifest.json + store/)")
    parser.add_argument("--out", required=True, help="folder for one case folder per configuration")
    parser.set_defaults(func=cmd_export)
