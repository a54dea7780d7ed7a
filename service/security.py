"""API keys: generation, hashing, roles (docs/spec/interfaces.md, "REST API").

Keys are 256-bit random tokens (``shm_`` + url-safe base64), so a single
SHA-256 is enough to store them: there is nothing to brute-force the way a
password would be. Only the hash and a short non-secret prefix (to tell keys
apart in listings) are stored; the clear key is shown once and never logged.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import re
import secrets
from pathlib import Path

ROLES: tuple[str, ...] = ("viewer", "engineer", "admin")
ROLE_RANK: dict[str, int] = {role: rank for rank, role in enumerate(ROLES)}
KEY_PREFIX = "shm_"


def new_key() -> str:
    return KEY_PREFIX + secrets.token_urlsafe(32)


def hash_key(key: str) -> str:
    return hashlib.sha256(key.encode("utf-8")).hexdigest()


def display_prefix(key: str) -> str:
    """The first characters of a key, safe to show (about 30 bits of 256)."""
    return key[: len(KEY_PREFIX) + 5]


def role_allows(role: str, required: str) -> bool:
    return ROLE_RANK.get(role, -1) >= ROLE_RANK[required]


def same_hash(a: str, b: str) -> bool:
    return hmac.compare_digest(a, b)


# An absolute POSIX path of two components or more, up to a space, quote, colon or comma.
_ABSOLUTE_PATH = re.compile(r"(?<![\w.~/-])/(?:[^\s/:'\",;()]+/)+([^\s/:'\",;()]*)")


def public_message(text: str, *roots: str | os.PathLike[str]) -> str:
    """``text`` with no server path: paths under ``roots`` (the data folder) become relative to them, and any
    other absolute path whose top folder exists on this machine becomes its file name.

    URL paths in messages (``/api/v1/crossings/...``) are kept: their top folder is not one of the server's.
    """
    for root in roots:
        for prefix in {str(root), os.path.realpath(root), str(Path(root).resolve())}:
            text = text.replace(prefix.rstrip("/") + "/", "")

    def name_only(match: re.Match) -> str:
        top = match.group(0).split("/")[1]
        return (match.group(1) or "(a server folder)") if os.path.isdir("/" + top) else match.group(0)

    return _ABSOLUTE_PATH.sub(name_only, text)
