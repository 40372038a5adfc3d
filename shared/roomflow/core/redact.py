"""Credentials kept out of logs, errors and reports: ``nats://alice:secret@host`` -> ``nats://alice:***@host``."""

from __future__ import annotations

import re
from urllib.parse import urlsplit

#: scheme://user:password@ (or scheme://token@) inside any text
_USERINFO = re.compile(r"(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*://)(?P<userinfo>[^/@\s'\"]+)@")


def _masked_userinfo(match: re.Match) -> str:
    user, colon, _ = match.group("userinfo").partition(":")
    return f"{match.group('scheme')}{user}:***@" if colon else f"{match.group('scheme')}***@"


def mask_url(text: str) -> str:
    """``text`` with the password (or a bare token) of every URL in it replaced by ``***``."""
    return _USERINFO.sub(_masked_userinfo, str(text))


def url_password(url: str) -> str | None:
    """The password (or bare token) a URL carries, or None."""
    try:
        parts = urlsplit(url)
        return parts.password or (parts.username if parts.username and parts.password is None
                                  and "@" in parts.netloc and ":" not in parts.netloc.split("@")[0] else None)
    except ValueError:
        return None


def redact(text: str, *secrets: str | None) -> str:
    """``text`` with URLs masked and every given secret (at least 3 characters) replaced by ``***``."""
    text = mask_url(str(text))
    for secret in secrets:
        if secret and len(secret) >= 3:
            text = text.replace(secret, "***")
    return text
