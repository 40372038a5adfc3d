"""Local folder store: objects under <root>/objects, records under <root>/records."""

from __future__ import annotations

import os
import shutil
import uuid
from pathlib import Path
from typing import BinaryIO

from roomflow.core.errors import NotFoundError, StoreError
from roomflow.core.hashing import CHUNK_BYTES
from roomflow.core.store.base import ArtifactStore


class FolderStore(ArtifactStore):
    """Artifacts in a local directory. Writes go to <root>/tmp then os.replace (atomic)."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root).expanduser().resolve()
        try:
            (self.root / "tmp").mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise StoreError(f"cannot create the artifact store folder {self.root}: {error.strerror}",
                             hint="pass --store a writable folder") from None
        self.url = self.root.as_uri()

    def _path(self, key: str) -> Path:
        return self.root / key

    def _has_key(self, key: str) -> bool:
        return self._path(key).is_file()

    def _put_key_from_file(self, key: str, path: Path) -> None:
        target = self._path(key)
        target.parent.mkdir(parents=True, exist_ok=True)
        temporary = self.root / "tmp" / f"{uuid.uuid4().hex}.part"
        with open(path, "rb") as source, open(temporary, "wb") as sink:
            shutil.copyfileobj(source, sink, CHUNK_BYTES)
            sink.flush()
            os.fsync(sink.fileno())
        os.replace(temporary, target)

    def _open_key(self, key: str) -> BinaryIO:
        try:
            return open(self._path(key), "rb")
        except FileNotFoundError:
            raise NotFoundError(f"artifact store {self.url} has no object {key}",
                                hint="re-run the stage that produces it") from None

    def _fetch_key_to(self, key: str, destination: Path) -> None:
        source = self._path(key)
        if not source.is_file():
            raise NotFoundError(f"artifact store {self.url} has no object {key}",
                                hint="re-run the stage that produces it")
        destination.parent.mkdir(parents=True, exist_ok=True)
        if destination.exists():
            destination.unlink()
        try:  # a read-only hard link costs nothing; objects are never modified in place
            os.link(source, destination)
            return
        except OSError:
            super()._fetch_key_to(key, destination)

    def _uri(self, key: str) -> str:
        return self._path(key).as_uri()

    def _list_keys(self, prefix: str) -> list[str]:
        base = self.root
        results = []
        folder = base / prefix.rsplit("/", 1)[0] if "/" in prefix else base
        if not folder.exists():
            return []
        for path in folder.rglob("*"):
            if path.is_file():
                key = path.relative_to(base).as_posix()
                if key.startswith(prefix):
                    results.append(key)
        return sorted(results)

    def _delete_key(self, key: str) -> None:
        self._path(key).unlink(missing_ok=True)
