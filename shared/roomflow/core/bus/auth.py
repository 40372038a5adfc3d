"""NATS credentials and the first connection, shared by workers and clients.

Credentials come from the URL (``nats://user:password@host:4222``) or, better (a URL ends up in
logs and process lists), from ROOMFLOW_NATS_USER / ROOMFLOW_NATS_PASSWORD or ROOMFLOW_NATS_TOKEN
(in Kubernetes: the ``roomflow-nats-auth`` Secret). Every URL shown to a person is masked
(``nats://alice:***@host``); a server refusing the credentials ends the wait at once with one line.
"""

from __future__ import annotations

import asyncio
import logging
import os
import time
from typing import Any

from roomflow.core.errors import RoomflowError
from roomflow.core.redact import mask_url, redact, url_password

USER_ENV, PASSWORD_ENV, TOKEN_ENV = "ROOMFLOW_NATS_USER", "ROOMFLOW_NATS_PASSWORD", "ROOMFLOW_NATS_TOKEN"
AUTH_HINT = (f"set {USER_ENV} and {PASSWORD_ENV} (or {TOKEN_ENV}) to the server's credentials; "
             "in Kubernetes the roomflow-nats-auth Secret")
#: seconds between repeated 'still cannot connect' warnings while waiting for the server
WARN_EVERY_S = 15.0


def credentials() -> dict[str, str]:
    """nats.connect keyword arguments for the credentials in the environment (may be empty)."""
    user, password, token = (os.environ.get(name) for name in (USER_ENV, PASSWORD_ENV, TOKEN_ENV))
    if token:
        return {"token": token}
    if user:
        return {"user": user, "password": password or ""}
    return {}


def secrets_of(url: str) -> list[str]:
    """Every secret that could appear in a message about this connection."""
    found = [url_password(url), os.environ.get(PASSWORD_ENV), os.environ.get(TOKEN_ENV)]
    return [secret for secret in found if secret]


def is_auth_error(error: BaseException) -> bool:
    text = str(error).lower()
    return "authorization violation" in text or "authentication" in text or type(error).__name__ in {
        "AuthorizationError", "AuthenticationError"}


async def connect_nats(url: str, name: str, wait_s: float, log: logging.Logger, hint: str,
                       stopping: asyncio.Event | None = None, **options: Any):
    """The first connection to NATS: None when ``stopping`` is set meanwhile.

    Raises one RoomflowError (URL masked) when the server refuses the credentials (at once) or
    does not answer within wait_s seconds. Failures while waiting are logged once, then every
    WARN_EVERY_S seconds; reconnects after that are the client's job (logged the same way).
    """
    import nats

    shown, secrets = mask_url(url), secrets_of(url)
    refused: asyncio.Future = asyncio.get_running_loop().create_future()
    last_warning = [0.0]

    async def on_error(error: Exception) -> None:
        if is_auth_error(error) and not refused.done():
            refused.set_result(error)
            return
        if time.monotonic() - last_warning[0] >= WARN_EVERY_S:
            last_warning[0] = time.monotonic()
            log.warning("NATS at %s: %s", shown, redact(str(error), *secrets))

    keywords = {"name": name, "error_cb": on_error, "connect_timeout": 5, "max_reconnect_attempts": -1,
                "allow_reconnect": True, **({} if url_password(url) else credentials()), **options}
    connecting = asyncio.ensure_future(nats.connect(url, **keywords))
    waiters = {connecting, refused}
    stop_wait = asyncio.ensure_future(stopping.wait()) if stopping is not None else None
    if stop_wait is not None:
        waiters.add(stop_wait)
    done, _ = await asyncio.wait(waiters, timeout=wait_s, return_when=asyncio.FIRST_COMPLETED)
    if stop_wait is not None:
        stop_wait.cancel()
    if connecting in done:
        try:
            return connecting.result()
        except Exception as error:  # noqa: BLE001 - turned into one clear line
            raise RoomflowError(f"cannot connect to NATS at {shown}: {redact(str(error), *secrets)}",
                                hint=hint) from None
    connecting.cancel()
    if refused in done:
        raise RoomflowError(f"NATS at {shown} refused the credentials ({redact(str(refused.result()), *secrets)})",
                            hint=AUTH_HINT)
    if stopping is not None and stopping.is_set():
        return None
    raise RoomflowError(f"cannot connect to NATS at {shown} within {wait_s:.0f} s", hint=hint)
