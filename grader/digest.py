"""The content hash: one digest that says two submissions are the same files, wherever they came from."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable


def content_hash(files: Iterable[tuple[str, bytes]]) -> str:
    """SHA-256 over (relative name, bytes) pairs in name order, so the order files came in does not count."""
    digest = hashlib.sha256()
    for name, data in sorted(files):
        # The name's NUL end and the data's fixed-length hash keep ("ab", "c") and ("a", "bc") apart.
        digest.update(name.encode() + b"\0" + hashlib.sha256(data).digest())
    return digest.hexdigest()
