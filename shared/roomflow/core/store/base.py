"""The artifact store interface: content-addressed objects plus small named records.

Safety rules every adapter inherits: a path from a tree manifest or a record name is a safe
relative path that stays inside its destination (InputError otherwise, before a byte is
written); objects are immutable: materialising one writes a fresh copy (never a link a user
could edit through) and checks its SHA-256, as does serving a cache hit; an object whose bytes
no longer match its name is moved to ``quarantine/`` and reported as :class:`CorruptObject`.
A failed write leaves no temporary file and is a retryable :class:`StoreWriteError`.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import tempfile
import time
from abc import ABC, abstractmethod
from pathlib import Path
from typing import BinaryIO, Literal

from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from roomflow.core.contracts.artifact import ArtifactRef, MediaType
from roomflow.core.contracts.loading import describe_validation_error
from roomflow.core.contracts.paths import confined, path_problem, safe_relative
from roomflow.core.errors import InputError, NotFoundError, StoreError
from roomflow.core.hashing import CHUNK_BYTES, sha256_bytes, sha256_file


class CorruptObject(StoreError):
    """A stored object's bytes do not match its SHA-256 name (edited or damaged): it was quarantined."""


class StoreWriteError(StoreError):
    """Writing to the store (or materialising from it) failed, e.g. disk full; may pass on retry."""


def write_failure(error: OSError, where: str) -> StoreWriteError:
    """One line for an OSError while writing ``where`` (disk full gets its own fix)."""
    if error.errno in (errno.ENOSPC, errno.EDQUOT):
        return StoreWriteError(f"no space left on the device while writing {where}",
                               hint="free disk space (or raise the quota) and run again: finished stages are cached")
    reason = error.strerror or str(error) or type(error).__name__
    return StoreWriteError(f"cannot write {where}: {reason}", hint="check the folder's permissions and free space")


class TreeManifest(BaseModel):
    """A TREE artifact's bytes: relative member path -> member ref."""

    model_config = ConfigDict(extra="forbid")

    kind: Literal["tree"]
    members: dict[str, ArtifactRef]

    @field_validator("members")
    @classmethod
    def _safe_members(cls, value: dict[str, ArtifactRef]) -> dict[str, ArtifactRef]:
        for member in value:
            if (problem := path_problem(member)) is not None:
                raise ValueError(f"member path {member!r} {problem}")
        return value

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
        """Copy an object's bytes to a new local file atomically, checking them against its SHA-256.

        The copy is the caller's own file: editing it never changes the store. A mismatch
        quarantines the object and raises CorruptObject; no partial file is left behind.
        """
        expected = key.rsplit("/", 1)[-1]
        try:
            destination.parent.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise write_failure(error, str(destination.parent)) from None
        temporary = destination.with_name(f".{destination.name}.{os.getpid()}.part")
        digest = hashlib.sha256()
        try:
            with self._open_key(key) as source, open(temporary, "wb") as target:
                while chunk := source.read(CHUNK_BYTES):
                    digest.update(chunk)
                    target.write(chunk)
            if key.startswith("objects/") and digest.hexdigest() != expected:
                raise self._corrupt(key, digest.hexdigest())
            if destination.is_symlink():
                destination.unlink()
            os.replace(temporary, destination)
        except OSError as error:
            raise write_failure(error, str(destination)) from None
        finally:
            temporary.unlink(missing_ok=True)

    def _quarantine_key(self, key: str) -> str:
        """Move an object out of ``objects/`` into ``quarantine/``; returns the new key."""
        target = f"quarantine/{key.rsplit('/', 1)[-1]}.{time.time_ns()}"
        with tempfile.TemporaryDirectory() as folder:
            copy = Path(folder) / "object"
            with self._open_key(key) as source, open(copy, "wb") as sink:
                while chunk := source.read(CHUNK_BYTES):
                    sink.write(chunk)
            self._put_key_from_file(target, copy)
        self._delete_key(key)
        return target

    def _corrupt(self, key: str, actual: str) -> CorruptObject:
        """Quarantine a mismatching object and describe it."""
        try:
            where = self._quarantine_key(key)
        except (OSError, StoreError) as error:
            where = f"(not quarantined: {error})"
        found = actual if " " in actual else f"its bytes hash to {actual[:12]}..."
        return CorruptObject(f"artifact store {self.url}: object {key} was modified ({found}): moved to {where}",
                             hint="run again: the stage that produced it re-runs (never edit files inside the "
                                  "store; edit the copies in your output folder)")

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
        path = _temporary_file(data)
        try:
            return self.put_file(path, media_type=media_type, name=name or "blob")
        finally:
            path.unlink(missing_ok=True)

    def put_tree(self, directory: Path | str, name: str | None = None) -> ArtifactRef:
        """Store every file under a directory; the tree manifest maps relative paths to refs.

        The manifest names members by content only (sha256, size, media type, name), never by a
        store URI, so a tree has the same sha256 (and its consumers the same cache keys) in every store.
        """
        directory = Path(directory)
        if not directory.is_dir():
            raise InputError(f"cannot store {directory}: not a directory")
        members: dict[str, dict] = {}
        total = 0
        for path in sorted(p for p in directory.rglob("*") if p.is_file()):
            ref = self.put_file(path)
            members[path.relative_to(directory).as_posix()] = ref.model_dump(mode="json", exclude={"uri"})
            total += ref.size
        manifest = json.dumps({"kind": "tree", "members": members}, sort_keys=True, indent=1).encode()
        sha256 = sha256_bytes(manifest)
        key = object_key(sha256)
        if not self._has_key(key):
            temporary = _temporary_file(manifest)
            try:
                self._put_key_from_file(key, temporary)
            finally:
                temporary.unlink(missing_ok=True)
        return ArtifactRef(uri=self._uri(key), sha256=sha256, size=total, media_type=MediaType.TREE,
                           name=name or directory.name)

    def exists(self, ref: ArtifactRef) -> bool:
        return self._has_key(object_key(ref.sha256))

    def open(self, ref: ArtifactRef) -> BinaryIO:
        """Stream an object's bytes (unchecked: use get_bytes, materialize or verify for checked reads)."""
        return self._open_key(object_key(ref.sha256))

    def get_bytes(self, ref: ArtifactRef) -> bytes:
        """An object's bytes, checked against its SHA-256 (CorruptObject on a mismatch)."""
        key = object_key(ref.sha256)
        with self._open_key(key) as handle:
            data = handle.read()
        if (actual := sha256_bytes(data)) != ref.sha256:
            raise self._corrupt(key, actual)
        return data

    def verify(self, ref: ArtifactRef) -> None:
        """Check an object (and every member of a tree) against its SHA-256, streaming.

        NotFoundError if one is missing; CorruptObject (the object quarantined) if one was modified.
        """
        members = self.tree_members(ref).values() if ref.is_tree else [ref]
        for member in members:
            key = object_key(member.sha256)
            digest = hashlib.sha256()
            with self._open_key(key) as handle:
                while chunk := handle.read(CHUNK_BYTES):
                    digest.update(chunk)
            if digest.hexdigest() != member.sha256:
                raise self._corrupt(key, digest.hexdigest())

    def tree_members(self, ref: ArtifactRef) -> dict[str, ArtifactRef]:
        """A tree's members by safe relative path, as refs into this store.

        InputError for a manifest that is not a tree or names a path outside the tree.
        """
        if not ref.is_tree:
            raise InputError(f"artifact {ref.name or ref.sha256[:12]} is not a directory (tree)")
        source = f"tree manifest {ref.name or ref.sha256[:12]}"
        try:
            document = json.loads(self.get_bytes(ref))
            members = document.get("members") if isinstance(document, dict) else None
            if isinstance(members, dict):  # members point into this store, whichever store wrote them
                document["members"] = {path: {**member, "uri": self._uri(object_key(str(member.get("sha256"))))}
                                       if isinstance(member, dict) else member for path, member in members.items()}
            manifest = TreeManifest.model_validate(document)
        except ValueError as error:
            text = describe_validation_error(error, source) if isinstance(error, ValidationError) else \
                f"{source}: not JSON: {error}"
            raise InputError(text, hint="a tree manifest maps relative paths inside the tree to refs") from None
        return {safe_relative(path, f"{source}: member"): member for path, member in manifest.members.items()}

    def materialize(self, ref: ArtifactRef, destination: Path | str) -> Path:
        """Write the artifact as a new local file (or directory for a tree) at destination.

        Files are copies checked against their SHA-256: editing them never changes the store.
        A tree member whose path would leave ``destination`` is refused before anything is written.
        """
        destination = Path(destination)
        if ref.is_tree:
            members = self.tree_members(ref)
            label = f"tree {ref.name or ref.sha256[:12]}: member"
            try:
                destination.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise write_failure(error, str(destination)) from None
            for relative in members:  # every member checked before a byte is written
                confined(destination, relative, label)
            for relative, member in members.items():  # and again as written (a link may appear meanwhile)
                self._fetch_key_to(object_key(member.sha256), confined(destination, relative, label))
            return destination
        self._fetch_key_to(object_key(ref.sha256), destination)
        return destination

    # --- records (cache index, run manifests): small JSON documents under a name ---------
    def put_record(self, name: str, data: bytes) -> None:
        key = _record_key(name)
        temporary = _temporary_file(data)
        try:
            self._put_key_from_file(key, temporary)
        finally:
            temporary.unlink(missing_ok=True)

    def get_record(self, name: str) -> bytes | None:
        key = _record_key(name)
        if not self._has_key(key):
            return None
        try:
            with self._open_key(key) as handle:
                return handle.read()
        except NotFoundError:
            return None

    def list_records(self, prefix: str = "") -> list[str]:
        if prefix and (problem := path_problem(prefix)) is not None:
            raise InputError(f"record prefix {prefix!r} {problem}", hint="give a folder of records, e.g. 'runs/'")
        return [key.removeprefix("records/") for key in self._list_keys(f"records/{prefix}")]

    def list_objects(self) -> list[str]:
        """sha256 of every stored object (for tests and garbage collection)."""
        return [key.rsplit("/", 1)[-1] for key in self._list_keys("objects/")]

    def delete_record(self, name: str) -> None:
        self._delete_key(_record_key(name))


def _record_key(name: str) -> str:
    return f"records/{safe_relative(name, 'record name')}"


def _temporary_file(data: bytes) -> Path:
    """A local temporary file holding data; StoreWriteError (nothing left behind) if the disk is full."""
    handle = tempfile.NamedTemporaryFile(delete=False, prefix="roomflow-", suffix=".part")
    path = Path(handle.name)
    try:
        with handle:
            handle.write(data)
    except OSError as error:
        path.unlink(missing_ok=True)
        raise write_failure(error, f"a temporary file in {path.parent}") from None
    return path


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
