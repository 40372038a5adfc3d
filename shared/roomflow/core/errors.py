"""Error types with a message a person can act on.

Every error a user can cause is a :class:`RoomflowError` carrying what went wrong and how to
fix it. The CLI prints ``error: <message>`` (plus ``hint: <fix>``) and exits non-zero; the bus
worker dead-letters :class:`InputError` jobs and retries :class:`TransientError` ones.
"""

from __future__ import annotations


class RoomflowError(Exception):
    """A failure the user can act on: ``message`` says what, ``hint`` says the fix."""

    def __init__(self, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint

    def __str__(self) -> str:
        return self.message if not self.hint else f"{self.message} (fix: {self.hint})"


class InputError(RoomflowError):
    """The job's inputs or parameters are invalid: retrying cannot help (dead-letter it)."""


class TransientError(RoomflowError):
    """A failure that may pass on retry (storage hiccup, a busy node)."""


class NotFoundError(RoomflowError):
    """A named object, bucket, stage or file does not exist."""


class StoreError(RoomflowError):
    """The artifact store cannot be reached or refuses the request (e.g. bad credentials)."""


class BackendUnavailable(RoomflowError):
    """A stage backend cannot run on this machine (no GPU, no checkpoint, no binary)."""
