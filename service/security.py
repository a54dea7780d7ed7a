"""API keys: generation, hashing, roles (docs/spec/interfaces.md, "REST API").

Keys are 256-bit random tokens (``shm_`` + url-safe base64), so a single
SHA-256 is enough to store them: there is nothing to brute-force the way a
password would be. Only the hash and a short non-secret prefix (to tell keys
apart in listings) are stored; the clear key is shown once and never logged.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets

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
