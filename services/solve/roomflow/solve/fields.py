"""Read OpenFOAM ascii outputs: internal fields of volume fields and function-object .dat tables."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np


def read_internal_field(path: Path, cells: int | None = None) -> np.ndarray:
    """The internalField of an ascii vol field file: (N,) for scalars, (N, 3) for vectors.

    A ``uniform`` field is broadcast to ``cells`` entries (required then)."""
    text = Path(path).read_text()
    match = re.search(r"internalField\s+(uniform|nonuniform)\s+", text)
    if match is None:
        raise ValueError(f"{path}: no internalField")
    rest = text[match.end():]
    if match.group(1) == "uniform":
        if cells is None:
            raise ValueError(f"{path}: uniform internalField needs the cell count")
        value = rest.split(";", 1)[0].strip()
        numbers = np.array(value.strip("()").split(), dtype=float)
        return np.tile(numbers, (cells, 1)) if numbers.size > 1 else np.full(cells, numbers[0])
    header = re.match(r"List<(\w+)>\s*(\d+)\s*\(", rest)
    if header is None:
        raise ValueError(f"{path}: cannot read the nonuniform list")
    kind, count = header.group(1), int(header.group(2))
    body = rest[header.end():]
    body = body[: body.index("\n)")]
    values = np.array(body.replace("(", " ").replace(")", " ").split(), dtype=float)
    if kind == "vector":
        return values.reshape(count, 3)
    return values.reshape(count)


def read_dat_table(path: Path) -> np.ndarray:
    """A function-object table (probes, volFieldValue, surfaceFieldValue): rows of floats, '#'
    comment lines skipped; shape (rows, columns) with time in column 0."""
    rows = []
    for line in Path(path).read_text().splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        rows.append([float(v) for v in line.replace("(", " ").replace(")", " ").split()])
    width = max((len(r) for r in rows), default=0)
    return np.array([r for r in rows if len(r) == width], dtype=float).reshape(-1, width)


def function_object_table(case_dir: Path, name: str, file_name: str) -> np.ndarray:
    """The table a function object ``name`` wrote, concatenated over its start-time folders."""
    root = Path(case_dir) / "postProcessing" / name
    folders = sorted((p for p in root.iterdir() if p.is_dir()), key=lambda p: float(p.name)) if root.exists() else []
    tables = [read_dat_table(folder / file_name) for folder in folders if (folder / file_name).exists()]
    if not tables:
        raise FileNotFoundError(f"function object {name!r} wrote no {file_name} under {root}")
    return np.concatenate(tables, axis=0)


def function_object_header(case_dir: Path, name: str, file_name: str, key: str) -> str | None:
    """The value of a ``# key : value`` header line of a function object's table (first start
    time), e.g. surfaceFieldValue's ``Area``; None when absent."""
    root = Path(case_dir) / "postProcessing" / name
    folders = sorted((p for p in root.iterdir() if p.is_dir()), key=lambda p: float(p.name)) if root.exists() else []
    for folder in folders:
        path = folder / file_name
        if not path.exists():
            continue
        for line in path.read_text().splitlines():
            if not line.startswith("#"):
                break
            label, _, value = line[1:].partition(":")
            if label.strip() == key:
                return value.strip()
    return None


def use_mean_fields(time_dir: Path, names: list[str]) -> list[str]:
    """Replace each field ``name`` in ``time_dir`` by the ``nameMean`` fieldAverage wrote there.

    Vol fields keep their own boundary conditions (a mean field's patches are all ``calculated``)
    and take the mean's internalField; ``phi`` (a surface field: patch values are the fluxes) is
    taken whole. The ``*Mean`` files are removed. Returns the names replaced."""
    time_dir = Path(time_dir)
    replaced = []
    for name in names:
        mean, own = time_dir / f"{name}Mean", time_dir / name
        if not mean.exists() or not own.exists():
            continue
        text = mean.read_text()
        if name == "phi":
            own.write_text(re.sub(rf"(object\s+){name}Mean;", rf"\g<1>{name};", text, count=1))
        else:
            internal = _INTERNAL.search(text)
            target = own.read_text()
            slot = _INTERNAL.search(target)
            if internal is None or slot is None:
                raise ValueError(f"{mean} or {own}: no internalField")
            own.write_text(target[: slot.start()] + internal.group(0) + target[slot.end():])
        mean.unlink()
        replaced.append(name)
    return replaced


_INTERNAL = re.compile(r"^internalField\s[^;]*;", re.M)  # list data has no ';' inside
