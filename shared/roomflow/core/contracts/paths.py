"""Paths that arrive from outside (jobs, tree manifests, refs, record keys, requests) made safe.

A safe relative path is POSIX, relative, non-empty, without ``..``, backslashes, NUL or a drive
letter; ``.`` and empty segments are dropped (``a/./b`` -> ``a/b``). :func:`confined` then joins
it to a destination and checks that the result, with every symlink already on disk resolved,
is still inside the destination, so nothing is ever written elsewhere.
"""

from __future__ import annotations

import os
from pathlib import Path, PurePosixPath

from roomflow.core.errors import InputError


def path_problem(text: object) -> str | None:
    """Why ``text`` is not a safe relative path, or None when it is one."""
    if not isinstance(text, str):
        return f"must be a string, got {type(text).__name__}"
    if not text.strip():
        return "is empty"
    if "\x00" in text:
        return "contains a NUL character"
    if "\\" in text:
        return "contains a backslash (use '/' between folders)"
    if text.startswith("/") or (len(text) >= 2 and text[1] == ":" and text[0].isalpha()):
        return "is an absolute path"
    parts = [part for part in text.split("/") if part not in ("", ".")]
    if ".." in parts:
        return "contains '..'"
    if not parts:
        return "names no file"
    return None


def safe_relative(text: str, what: str) -> str:
    """``text`` reduced to a clean relative POSIX path; InputError naming ``what`` otherwise."""
    problem = path_problem(text)
    if problem is not None:
        raise InputError(f"{what} {text!r} {problem}",
                         hint="use a relative path inside its folder, e.g. 'frames/frame_0000.jpg'")
    return PurePosixPath(*[part for part in text.split("/") if part not in ("", ".")]).as_posix()


def name_problem(text: object) -> str | None:
    """Why ``text`` is not a single safe file name (no folder part), or None."""
    problem = path_problem(text)
    if problem is None and "/" in str(text).strip("/"):
        return "contains '/' (a file name, not a path, is expected)"
    return problem


def confined(root: Path | str, relative: str, what: str) -> Path:
    """``root / relative`` after checking it cannot leave ``root`` (also through existing symlinks)."""
    root = Path(root)
    clean = safe_relative(relative, what)
    target = root / clean
    real_root = Path(os.path.realpath(root))
    real_parent = Path(os.path.realpath(target.parent))
    if real_parent != real_root and real_root not in real_parent.parents:
        raise InputError(f"{what} {relative!r} leads outside {root} (through a symbolic link)",
                         hint="remove the link or choose another destination folder")
    if target.is_symlink():
        raise InputError(f"{what} {relative!r} is a symbolic link in {root}; refusing to write through it",
                         hint="remove the link or choose another destination folder")
    return target
