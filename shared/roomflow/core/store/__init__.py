"""Artifact stores: one interface (:class:`ArtifactStore`), a local folder and S3 (minio) adapter.

``open_store(url)``: ``/path`` or ``file:///path`` -> FolderStore; ``s3+http://host:port/bucket[/prefix]``
(or ``s3+https://``) -> S3Store with credentials from ROOMFLOW_S3_ACCESS_KEY / ROOMFLOW_S3_SECRET_KEY
(falling back to AWS_ACCESS_KEY_ID / AWS_SECRET_ACCESS_KEY).
"""

from roomflow.core.store.base import ArtifactStore, open_store

__all__ = ["ArtifactStore", "open_store"]
