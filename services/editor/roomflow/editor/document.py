"""scene.json with revisions: every saved revision is kept in a history folder beside it.

Layout: ``scene.json`` (the current revision, written atomically: temp file + rename, so a reader
never sees half a file and a scene.json hard-linked into the artifact store is replaced, never
modified in place) and ``scene.history/r000001.json ...`` (one file per revision, never rewritten).
The current revision is the newest history file, read again on every request, so two editor
processes on one scene see each other's saves (a revision file is created exclusively: two saves can
never both become revision N); a scene.json changed outside the editor (a re-run, a hand edit)
becomes a new revision when the editor opens it.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import threading
from datetime import datetime, timezone
from pathlib import Path

from roomflow.core.contracts.loading import load_model
from roomflow.core.contracts.scene import Scene
from roomflow.core.errors import InputError

_REVISION_FILE = re.compile(r"^r(\d{6,})\.json$")


class StaleRevision(Exception):
    """A save started from an older revision than the current one."""

    def __init__(self, current: int) -> None:
        super().__init__(f"the scene was saved at revision {current} since")
        self.current = current


def _utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def _write_atomically(path: Path, data: bytes, exclusive: bool = False) -> None:
    """Write ``data`` to ``path`` through a temporary file; ``exclusive``: FileExistsError if it exists."""
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as sink:
            sink.write(data)
            sink.flush()
            os.fsync(sink.fileno())
        if exclusive:
            os.link(temporary, path)  # fails when another process made this revision first
            os.unlink(temporary)
        else:
            os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


class SceneDocument:
    """The edited scene.json and its history; thread-safe (one lock around every read and save)."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path).resolve()
        self.history_dir = self.path.with_name(f"{self.path.stem}.history")
        self._lock = threading.Lock()
        scene = load_model(Scene, self.path)
        try:
            self.history_dir.mkdir(exist_ok=True)
        except OSError as error:
            raise InputError(f"cannot create the history folder {self.history_dir}: {error.strerror}",
                             hint="open a scene in a folder you can write to") from None
        self._revision = self._newest()
        on_disk = self.path.read_bytes()
        if self._revision == 0 or self._revision_path(self._revision).read_bytes() != on_disk:
            self._revision += 1
            _write_atomically(self._revision_path(self._revision), on_disk)
        self._scene = scene

    def _revision_path(self, revision: int) -> Path:
        return self.history_dir / f"r{revision:06d}.json"

    def _newest(self) -> int:
        numbers = [int(m.group(1)) for p in self.history_dir.iterdir() if (m := _REVISION_FILE.match(p.name))]
        return max(numbers, default=0)

    @property
    def revision(self) -> int:
        return self._revision

    def _refresh(self) -> None:
        """Catch up with revisions another process saved (call with the lock held)."""
        newest = self._newest()
        if newest > self._revision:
            self._revision, self._scene = newest, self.at(newest)

    def current(self) -> tuple[int, Scene]:
        with self._lock:
            self._refresh()
            return self._revision, self._scene

    def current_bytes(self) -> bytes:
        """scene.json as stored (the exact bytes a pipeline run hashes)."""
        with self._lock:
            return self.path.read_bytes()

    def save(self, scene: Scene, base_revision: int) -> int:
        """Write ``scene`` as the next revision; StaleRevision when ``base_revision`` is not the current one."""
        data = (scene.model_dump_json(indent=1) + "\n").encode()
        with self._lock:
            self._refresh()
            if base_revision != self._revision:
                raise StaleRevision(self._revision)
            revision = self._revision + 1
            try:
                _write_atomically(self._revision_path(revision), data, exclusive=True)
            except FileExistsError:
                self._refresh()
                raise StaleRevision(self._revision) from None
            _write_atomically(self.path, data)
            self._revision, self._scene = revision, scene
            return revision

    def history(self) -> list[dict]:
        """Every kept revision, oldest first: revision, saved_at (file time, UTC), object and occupant counts."""
        entries = []
        with self._lock:
            for revision in range(1, self._revision + 1):
                path = self._revision_path(revision)
                if not path.exists():
                    continue
                data = json.loads(path.read_bytes())
                saved = datetime.fromtimestamp(path.stat().st_mtime, timezone.utc).isoformat(timespec="milliseconds")
                entries.append({"revision": revision, "saved_at": saved, "objects": len(data.get("objects", [])),
                                "occupants": len(data.get("occupants", []))})
        return entries

    def at(self, revision: int) -> Scene:
        """The scene of a kept revision (KeyError when there is none)."""
        path = self._revision_path(revision)
        if not path.is_file():
            raise KeyError(revision)
        return Scene.model_validate_json(path.read_bytes())


def utc_now() -> str:
    return _utc_now()
