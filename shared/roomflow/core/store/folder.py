"""Local folder store: objects under <root>/objects, records under <root>/records.

Objects are written read-only (0444) and handed out as copies, never as links; a modified one
is moved to <root>/quarantine. Every key is a safe relative path confined to the root.
"""

from __future__ import annotations

import os
import shutil
import stat
import time
import uuid
from pathlib import Path
from typing import BinaryIO

from roomflow.core.contracts.paths import confined
from roomflow.core.errors import NotFoundError, StoreError
from roomflow.core.hashing import CHUNK_BYTES
from roomflow.core.store.base import ArtifactStore, write_failure

READ_ONLY = stat.S_IRUSR | stat.S_IRGRP | stat.S_IROTH  # 0444: an object never changes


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
        return confined(self.root, key, "store key")

    def _has_key(self, key: str) -> bool:
        return self._path(key).is_file()

    def _put_key_from_file(self, key: str, path: Path) -> None:
        target = self._path(key)
        temporary = self.root / "tmp" / f"{uuid.uuid4().hex}.part"
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "rb") as source, open(temporary, "wb") as sink:
                shutil.copyfileobj(source, sink, CHUNK_BYTES)
                sink.flush()
                os.fsync(sink.fileno())
            if key.startswith("objects/"):
                os.chmod(temporary, READ_ONLY)
            os.replace(temporary, target)
        except OSError as error:
            raise write_failure(error, f"the artifact store {self.root}") from None
        finally:
            temporary.unlink(missing_ok=True)

    def _open_key(self, key: str) -> BinaryIO:
        try:
            return open(self._path(key), "rb")
        except FileNotFoundError:
            raise NotFoundError(f"artifact store {self.url} has no object {key}",
                                hint="re-run the stage that produces it") from None

    def _quarantine_key(self, key: str) -> str:
        target = f"quarantine/{key.rsplit('/', 1)[-1]}.{time.time_ns()}"
        path = self._path(target)
        path.parent.mkdir(parents=True, exist_ok=True)
        os.replace(self._path(key), path)
        return target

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
