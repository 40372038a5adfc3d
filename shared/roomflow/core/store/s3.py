"""S3-compatible store (MinIO, AWS S3, nanio) through the ``minio`` client.

URL: ``s3+http://HOST:PORT/BUCKET[/PREFIX]`` or ``s3+https://...``. Credentials come from
ROOMFLOW_S3_ACCESS_KEY / ROOMFLOW_S3_SECRET_KEY, else AWS_ACCESS_KEY_ID / AWS_SECRET_ACCESS_KEY.
Uploads stream from disk (multipart for large files); S3 makes an object visible only once
its upload completes, so readers never see half an object.
"""

from __future__ import annotations

import logging
import os
import re
from pathlib import Path
from typing import BinaryIO
from urllib.parse import urlsplit

from roomflow.core.contracts.paths import safe_relative
from roomflow.core.errors import InputError, NotFoundError, StoreError
from roomflow.core.redact import mask_url
from roomflow.core.store.base import ArtifactStore

#: S3 bucket naming rules: 3-63 lowercase letters, digits, dots and hyphens, starting and ending alphanumeric
BUCKET_PATTERN = re.compile(r"^[a-z0-9][a-z0-9.-]{1,61}[a-z0-9]$")

#: multipart upload part size (x10000 parts = 80 GiB max object); minio holds about five parts
#: in memory at once while uploading (~40 MiB), whatever the file size
PART_BYTES = 8 * 1024 * 1024

_CREDENTIAL_CODES = {"InvalidAccessKeyId", "SignatureDoesNotMatch", "AccessDenied", "InvalidToken",
                     "ExpiredToken"}


class _StreamingBody:
    """A file-like wrapper of a urllib3 response that releases the connection on close."""

    def __init__(self, response) -> None:
        self._response = response

    def read(self, size: int = -1) -> bytes:
        return self._response.read() if size is None or size < 0 else self._response.read(size)

    def close(self) -> None:
        self._response.close()
        self._response.release_conn()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _http_client():
    """urllib3 pool: 10 s to connect, 5 min per read, 3 retries on connection errors and 5xx (~1.5 s)."""
    import certifi
    import urllib3

    return urllib3.PoolManager(
        timeout=urllib3.Timeout(connect=10.0, read=300.0), maxsize=10, cert_reqs="CERT_REQUIRED",
        ca_certs=os.environ.get("SSL_CERT_FILE") or certifi.where(),
        retries=urllib3.Retry(total=3, backoff_factor=0.2, status_forcelist=[500, 502, 503, 504]))


class _QuietRetries(logging.Filter):
    """urllib3 logs a warning per retried connection; the one StoreError that follows says it all."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith("Retrying") or logging.getLogger("roomflow").isEnabledFor(logging.DEBUG)


logging.getLogger("urllib3.connectionpool").addFilter(_QuietRetries())


def _root_reason(error: BaseException) -> str:
    """The innermost cause of a connection failure in a few words (urllib3 nests three reprs deep)."""
    seen = 0
    while seen < 10:
        seen += 1
        inner = getattr(error, "reason", None) or error.__cause__ or error.__context__
        if not isinstance(inner, BaseException) or inner is error:
            break
        error = inner
    text = str(error)
    if isinstance(error, OSError) and error.strerror:
        return error.strerror.lower()
    match = re.search(r"\[Errno -?\d+\] ([^')\]]+)", text)
    if match:
        return match.group(1).strip().lower()
    return text.split(": ")[-1].strip() or type(error).__name__


class S3Store(ArtifactStore):
    def __init__(self, endpoint: str, bucket: str, prefix: str = "", secure: bool = False,
                 access_key: str | None = None, secret_key: str | None = None, region: str | None = None) -> None:
        from minio import Minio

        self.bucket = bucket
        self.prefix = prefix.strip("/")
        scheme = "s3+https" if secure else "s3+http"
        self.url = f"{scheme}://{endpoint}/{bucket}" + (f"/{self.prefix}" if self.prefix else "")
        self.client = Minio(endpoint, access_key=access_key, secret_key=secret_key, secure=secure,
                            region=region or "us-east-1", http_client=_http_client())
        self._check_bucket()

    @classmethod
    def from_url(cls, url: str) -> "S3Store":
        """Parse ``s3+http(s)://HOST:PORT/BUCKET[/PREFIX]``; InputError (secrets masked) for a bad one."""
        shown = mask_url(url)
        try:
            parts = urlsplit(url)
            port = parts.port
        except ValueError as error:
            raise InputError(f"store URL {shown} is malformed: {error}",
                             hint="write it as s3+http://HOST:PORT/BUCKET[/PREFIX]") from None
        if parts.username is not None or parts.password is not None:
            raise InputError(f"store URL {shown} carries credentials",
                             hint="drop them from the URL (it is logged and recorded) and set ROOMFLOW_S3_ACCESS_KEY "
                                  "and ROOMFLOW_S3_SECRET_KEY instead")
        path = parts.path.strip("/")
        if not parts.hostname or not path:
            raise InputError(f"store URL {shown} must name an endpoint and a bucket",
                             hint="write it as s3+http://HOST:PORT/BUCKET[/PREFIX]")
        bucket, _, prefix = path.partition("/")
        if not BUCKET_PATTERN.match(bucket) or ".." in bucket:
            raise InputError(f"store URL {shown}: {bucket!r} is not a valid S3 bucket name",
                             hint="bucket names are 3-63 lowercase letters, digits, '.' and '-', "
                                  "starting and ending with a letter or digit")
        if prefix:
            prefix = safe_relative(prefix, f"store URL {shown}: prefix")
        access = os.environ.get("ROOMFLOW_S3_ACCESS_KEY") or os.environ.get("AWS_ACCESS_KEY_ID")
        secret = os.environ.get("ROOMFLOW_S3_SECRET_KEY") or os.environ.get("AWS_SECRET_ACCESS_KEY")
        endpoint = parts.hostname if port is None else f"{parts.hostname}:{port}"
        if ":" in parts.hostname:  # IPv6 literal
            endpoint = f"[{parts.hostname}]" + (f":{port}" if port is not None else "")
        return cls(endpoint, bucket, prefix, secure=parts.scheme == "s3+https",
                   access_key=access, secret_key=secret)

    # --- errors -------------------------------------------------------------------------
    def _translate(self, error: Exception, key: str | None = None) -> Exception:
        from minio.error import S3Error

        if isinstance(error, S3Error):
            if error.code == "NoSuchBucket":
                return StoreError(f"S3 bucket {self.bucket!r} does not exist at {self.url}",
                                  hint=f"create the bucket {self.bucket!r} or point --store at an existing one")
            if error.code in _CREDENTIAL_CODES:
                return StoreError(f"S3 at {self.url} refused the credentials ({error.code})",
                                  hint="set ROOMFLOW_S3_ACCESS_KEY and ROOMFLOW_S3_SECRET_KEY to a valid key pair")
            if error.code in {"NoSuchKey", "NoSuchObject"}:
                return NotFoundError(f"artifact store {self.url} has no object {key}",
                                     hint="re-run the stage that produces it")
            return StoreError(f"S3 at {self.url}: {error.code}: {error.message}")
        if isinstance(error, (ConnectionError, OSError)) or "MaxRetryError" in type(error).__name__:
            return StoreError(f"cannot reach S3 at {self.url}: {_root_reason(error)}",
                              hint="check the endpoint and that the server runs")
        return error

    def _check_bucket(self) -> None:
        try:
            exists = self.client.bucket_exists(self.bucket)
        except Exception as error:  # noqa: BLE001 - translated into a clear StoreError
            raise self._translate(error) from None
        if not exists:
            raise StoreError(f"S3 bucket {self.bucket!r} does not exist at {self.url}",
                             hint=f"create the bucket {self.bucket!r} or point --store at an existing one")

    def _full(self, key: str) -> str:
        key = safe_relative(key, "store key")
        return f"{self.prefix}/{key}" if self.prefix else key

    def verify(self, ref) -> None:
        """Cache-hit check without downloading: every object (tree members too) exists at its size.

        S3 objects are never handed out as links a user could edit, and S3 checks its own
        bytes; a full SHA-256 check happens whenever an object is materialised or read.
        """
        from minio.error import S3Error

        from roomflow.core.store.base import object_key

        for member in (self.tree_members(ref).values() if ref.is_tree else [ref]):
            key = object_key(member.sha256)
            try:
                size = self.client.stat_object(self.bucket, self._full(key)).size
            except S3Error as error:
                raise self._translate(error, key) from None
            except Exception as error:  # noqa: BLE001
                raise self._translate(error, key) from None
            if size != member.size:
                raise self._corrupt(key, f"size {size} B, not {member.size} B")

    # --- primitives ---------------------------------------------------------------------
    def _has_key(self, key: str) -> bool:
        from minio.error import S3Error

        try:
            self.client.stat_object(self.bucket, self._full(key))
            return True
        except S3Error as error:
            if error.code in {"NoSuchKey", "NoSuchObject", "ResourceNotFound"}:
                return False
            raise self._translate(error, key) from None
        except Exception as error:  # noqa: BLE001
            raise self._translate(error, key) from None

    def _put_key_from_file(self, key: str, path: Path) -> None:
        try:
            self.client.fput_object(self.bucket, self._full(key), str(path), part_size=PART_BYTES)
        except Exception as error:  # noqa: BLE001
            raise self._translate(error, key) from None

    def _open_key(self, key: str) -> BinaryIO:
        try:
            return _StreamingBody(self.client.get_object(self.bucket, self._full(key)))  # type: ignore[return-value]
        except Exception as error:  # noqa: BLE001
            raise self._translate(error, key) from None

    def _uri(self, key: str) -> str:
        return f"s3://{self.bucket}/{self._full(key)}"

    def _list_keys(self, prefix: str) -> list[str]:
        try:
            objects = self.client.list_objects(self.bucket, prefix=self._full(prefix), recursive=True)
            start = len(self.prefix) + 1 if self.prefix else 0
            return sorted(obj.object_name[start:] for obj in objects)
        except Exception as error:  # noqa: BLE001
            raise self._translate(error) from None

    def _delete_key(self, key: str) -> None:
        try:
            self.client.remove_object(self.bucket, self._full(key))
        except Exception as error:  # noqa: BLE001
            raise self._translate(error, key) from None
