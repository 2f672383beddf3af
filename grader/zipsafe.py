"""The zip-safety rule: which entries of an archive are never unpacked, whoever unpacks it.

Both readers of zips (a student's upload in ``grader.submission``, a class download in
``grader.extract``) refuse the same things with these checks and constants, each in its own words.
"""

from __future__ import annotations

import enum
import re
import stat
import zipfile

# Shader text compresses about 4:1; an entry that shrinks more than this is a zip bomb.  Small entries are
# let through whatever their ratio (a run of spaces), so the check starts at RATIO_FLOOR declared bytes.
MAX_RATIO = 100
RATIO_FLOOR = 1024 * 1024


class Unsafe(enum.Enum):
    """Why an entry is refused."""

    CONTROL = "the name contains control characters"
    ABSOLUTE = "absolute path"
    ESCAPES = "path escapes the folder ('..', zip-slip)"
    SYMLINK = "symbolic link"
    ENCRYPTED = "password-protected"
    OVERSIZED = "declares more bytes than the limit per file"
    BOMB = "zip bomb"


def name_problem(name: str) -> Unsafe | None:
    """Why an entry's name is unsafe to unpack (control characters, absolute, ``..``), or None."""
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        return Unsafe.CONTROL
    return path_escapes(name)


def path_escapes(name: str) -> Unsafe | None:
    """Whether a relative name would land outside its folder (absolute, a drive, ``..``), or None."""
    path = name.replace("\\", "/")  # a zip made on Windows may use either separator
    if path.startswith("/") or re.match(r"[A-Za-z]:", path):
        return Unsafe.ABSOLUTE
    if ".." in path.split("/"):
        return Unsafe.ESCAPES
    return None


def is_bomb(info: zipfile.ZipInfo) -> bool:
    """Whether the entry declares a compression ratio no shader or project reaches."""
    return info.file_size > RATIO_FLOOR and info.file_size > MAX_RATIO * info.compress_size


def entry_problem(info: zipfile.ZipInfo, name: str | None = None, max_bytes: int | None = None) -> Unsafe | None:
    """The first reason to refuse the entry, from what its header declares, or None.

    Args:
        info: the entry.
        name: its name as the caller decoded it (default: ``info.filename``).
        max_bytes: the most one entry may declare (default: no limit per entry).
    """
    problem = name_problem(info.filename if name is None else name)
    if problem is not None:
        return problem
    if stat.S_ISLNK(info.external_attr >> 16):
        return Unsafe.SYMLINK
    if info.flag_bits & 0x1:
        return Unsafe.ENCRYPTED
    if max_bytes is not None and info.file_size > max_bytes:
        return Unsafe.OVERSIZED
    if is_bomb(info):
        return Unsafe.BOMB
    return None
