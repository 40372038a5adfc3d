"""The artifact store interface: content-addressed objects plus small named records."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from abc import ABC, abstractmethod
from pathlib import Path
from typing import BinaryIO

from roomflow.core.contracts.artifact import ArtifactRef, MediaType
from roomflow.core.errors import InputError, NotFoundError
from roomflow.core.hashing import CHUNK_BYTES, sha256_bytes, sha256_file

_MEDIA_BY_SUFFIX = {
    ".json": MediaType.JSON, ".npy": MediaType.NPY, ".mp4": MediaType.MP4, ".png": MediaType.PNG,
    ".jpg": MediaType.JPEG, ".jpeg": MediaType.JPEG, ".stl": MediaType.STL, ".ply": MediaType.PLY,
    ".html": MediaType.HTML, ".csv": MediaType.CSV, ".txt": MediaType.TEXT, ".log": MediaType.TEXT,
    ".tar": MediaType.TAR,
}


def guess_media_type(path: Path) -> str:
    return _MEDIA_BY_SUFFIX.get(path.suffix.lower(), MediaType.BINARY)


def object_key(sha256: str) -> str:
    """Key of an object's bytes: objects/<first two hex>/<sha256>."""
    return f"objects/{sha256[:2]}/{sha256}"


class ArtifactStore(ABC):
    """Content-addressed bytes (``objects/``) and small mutable records (``records/``).

    Writes are atomic: a reader sees a whole object or none. Large files are streamed, never
    read whole into memory. Equal bytes share one object, so re-putting is free.
    """

    url: str

    # --- adapter primitives -------------------------------------------------------------
    @abstractmethod
    def _has_key(self, key: str) -> bool: ...

    @abstractmethod
    def _put_key_from_file(self, key: str, path: Path) -> None:
        """Store the file's bytes at key, atomically."""

    @abstractmethod
    def _open_key(self, key: str) -> BinaryIO:
        """A readable binary stream of the bytes at key; NotFoundError if absent."""

    @abstractmethod
    def _uri(self, key: str) -> str: ...

    @abstractmethod
    def _list_keys(self, prefix: str) -> list[str]: ...

    @abstractmethod
    def _delete_key(self, key: str) -> None: ...

    def _fetch_key_to(self, key: str, destination: Path) -> None:
        """Copy key's bytes to a local file atomically (adapters may link instead)."""
        destination.parent.mkdir(parents=True, exist_ok=True)
        temporary = destination.with_name(f".{destination.name}.{os.getpid()}.part")
        with self._open_key(key) as source, open(temporary, "wb") as target:
            shutil.copyfileobj(source, target, CHUNK_BYTES)
        temporary.replace(destination)

    # --- objects ------------------------------------------------------------------------
    def put_file(self, path: Path | str, media_type: str | None = None, name: str | None = None) -> ArtifactRef:
        """Store a file (streamed) and return its ArtifactRef."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"cannot store {path}: not a file")
        sha256, size = sha256_file(path)
        key = object_key(sha256)
        if not self._has_key(key):
            self._put_key_from_file(key, path)
        return ArtifactRef(uri=self._uri(key), sha256=sha256, size=size,
                           media_type=media_type or guess_media_type(path), name=name or path.name)

    def put_bytes(self, data: bytes, media_type: str = MediaType.BINARY, name: str | None = None) -> ArtifactRef:
        with tempfile.NamedTemporaryFile(delete=False) as handle:
            handle.write(data)
        try:
            return self.put_file(Path(handle.name), media_type=media_type, name=name or "blob")
        finally:
            os.unlink(handle.name)

    def put_tree(self, directory: Path | str, name: str | None = None) -> ArtifactRef:
        """Store every file under a directory; the tree manifest maps relative paths to refs."""
        directory = Path(directory)
        if not directory.is_dir():
            raise InputError(f"cannot store {directory}: not a directory")
        members: dict[str, dict] = {}
        total = 0
        for path in sorted(p for p in directory.rglob("*") if p.is_file()):
            ref = self.put_file(path)
            members[path.relative_to(directory).as_posix()] = ref.model_dump(mode="json")
            total += ref.size
        manifest = json.dumps({"kind": "tree", "members": members}, sort_keys=True, indent=1).encode()
        sha256 = sha256_bytes(manifest)
        key = object_key(sha256)
        if not self._has_key(key):
            with tempfile.NamedTemporaryFile(delete=False) as handle:
                handle.write(manifest)
            try:
                self._put_key_from_file(key, Path(handle.name))
            finally:
                os.unlink(handle.name)
        return ArtifactRef(uri=self._uri(key), sha256=sha256, size=total, media_type=MediaType.TREE,
                           name=name or directory.name)

    def exists(self, ref: ArtifactRef) -> bool:
        return self._has_key(object_key(ref.sha256))

    def open(self, ref: ArtifactRef) -> BinaryIO:
        """Stream an object's bytes."""
        return self._open_key(object_key(ref.sha256))

    def get_bytes(self, ref: ArtifactRef) -> bytes:
        with self.open(ref) as handle:
            return handle.read()

    def tree_members(self, ref: ArtifactRef) -> dict[str, ArtifactRef]:
        if not ref.is_tree:
            raise InputError(f"artifact {ref.name or ref.sha256[:12]} is not a directory (tree)")
        manifest = json.loads(self.get_bytes(ref))
        return {path: ArtifactRef.model_validate(member) for path, member in manifest["members"].items()}

    def materialize(self, ref: ArtifactRef, destination: Path | str) -> Path:
        """Make the artifact available as a local file (or directory for a tree) at destination."""
        destination = Path(destination)
        if ref.is_tree:
            destination.mkdir(parents=True, exist_ok=True)
            for relative, member in self.tree_members(ref).items():
                self._fetch_key_to(object_key(member.sha256), destination / relative)
            return destination
        self._fetch_key_to(object_key(ref.sha256), destination)
        return destination

    # --- records (cache index, run manifests): small JSON documents under a name ---------
    def put_record(self, name: str, data: bytes) -> None:
        with tempfile.NamedTemporaryFile(delete=False) as handle:
            handle.write(data)
        try:
            self._put_key_from_file(f"records/{name}", Path(handle.name))
        finally:
            os.unlink(handle.name)

    def get_record(self, name: str) -> bytes | None:
        key = f"records/{name}"
        if not self._has_key(key):
            return None
        try:
            with self._open_key(key) as handle:
                return handle.read()
        except NotFoundError:
            return None

    def list_records(self, prefix: str = "") -> list[str]:
        return [key.removeprefix("records/") for key in self._list_keys(f"records/{prefix}")]

    def list_objects(self) -> list[str]:
        """sha256 of every stored object (for tests and garbage collection)."""
        return [key.rsplit("/", 1)[-1] for key in self._list_keys("objects/")]

    def delete_record(self, name: str) -> None:
        self._delete_key(f"records/{name}")


def open_store(url: str | Path) -> ArtifactStore:
    """Open a store from a URL or a folder path (see the package docstring)."""
    text = str(url)
    if text.startswith(("s3+http://", "s3+https://")):
        from roomflow.core.store.s3 import S3Store

        return S3Store.from_url(text)
    if text.startswith("s3://"):
        raise InputError(f"store URL {text!r} has no endpoint",
                         hint="write it as s3+http://HOST:PORT/BUCKET[/PREFIX] (or s3+https://)")
    from roomflow.core.store.folder import FolderStore

    return FolderStore(Path(text.removeprefix("file://")))
