"""A class's submissions, unpacked safely: an LMS bulk download (folder or zip) into one folder per student.

Every entry is copied into ``DIR/submissions/<student>/`` or refused with a reason: ``..`` and absolute
paths (zip-slip), symbolic links, names that are not text (undecodable or with control characters),
oversized entries and zip bombs (declared size, compression ratio, and the bytes actually read), and
password-protected or unreadable zips.  Nothing is written outside the destination folder.  Nested zips
(a student's own zip inside the class download) are unpacked the same way, into the student's folder.
"""

from __future__ import annotations

import hashlib
import io
import re
import shutil
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from grader import digest
from grader.zipsafe import MAX_RATIO, Unsafe, entry_problem, name_problem

MAX_ENTRY_BYTES = 16 * 1024 * 1024  # a single file; shaders and projects are far smaller
MAX_TOTAL_BYTES = 1024 * 1024 * 1024  # the whole class, unpacked
MAX_ENTRIES = 100_000
MAX_NESTING = 3  # zips inside zips

# Moodle: "Full Name_12345_assignsubmission_file_" (a folder), or the same prefix on each file when the
# download is not in folders.  12345 is the participant id the grading worksheet's Identifier uses.
MOODLE = re.compile(r"^(?P<name>.+?)_(?P<id>\d+)_assign(?:submission|feedback)_[a-z]+_(?P<rest>.*)$")
# Canvas: "name_userid_attemptid_file" (or "name_LATE_userid_attemptid_file"); the user id is the
# gradebook's ID column.
CANVAS = re.compile(r"^(?P<name>[a-z0-9-]+?)(?:_late)?_(?P<id>\d+)_(?P<attempt>\d+)_(?P<rest>.+)$")
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class Refusal:
    """An entry that was not unpacked, and why."""

    entry: str
    reason: str
    student: str | None = None


@dataclass
class Student:
    """One student's submission: who, and the folder their files were unpacked into."""

    id: str
    name: str
    folder: Path
    entries: list[str] = field(default_factory=list)


@dataclass
class Extraction:
    """Every student found in the source, and every entry refused."""

    students: list[Student]
    refused: list[Refusal]


class _Budget:
    """The bytes the whole extraction may still write (against zip bombs spread over many entries)."""

    def __init__(self) -> None:
        self.left = MAX_TOTAL_BYTES
        self.entries = 0


def identify(name: str, id_pattern: re.Pattern[str] | None = None) -> tuple[str, str, str]:
    """(student id, display name, the file name inside the submission or '') for a top-level entry."""
    if id_pattern is not None and (m := id_pattern.search(name)):
        groups = m.groupdict()
        sid = groups.get("id") or (m.group(1) if m.groups() else m.group(0))
        return sid, groups.get("name") or sid, ""
    if m := MOODLE.match(name):
        return m["id"], m["name"], m["rest"]
    if m := CANVAS.match(name.lower()):
        # The original spelling of the rest (a file name) is kept; only the match is case-insensitive.
        return m["id"], m["name"], name[m.start("rest"):]
    path = PurePosixPath(name)
    stem = path.stem if path.suffix.lower() in (".zip", ".frag", ".vert", ".fs", ".vs", ".glsl", ".sprj",
                                                ".txt", ".hlsl") else name
    return stem, stem, name if stem != name else ""


def _decoded_name(info: zipfile.ZipInfo) -> str | None:
    """The entry's name as text, or None when it is not UTF-8 (a zip without the UTF-8 flag is decoded as
    cp437 by zipfile; most tools really write UTF-8 there, anything else is refused, never guessed)."""
    if info.flag_bits & 0x800 or info.filename.isascii():
        return info.filename
    try:
        return info.filename.encode("cp437").decode("utf-8")
    except (UnicodeEncodeError, UnicodeDecodeError):
        return None


def _reason(info: zipfile.ZipInfo, name: str) -> str | None:
    """Why the entry is refused, in the batch's words, or None."""
    problem = entry_problem(info, name, MAX_ENTRY_BYTES)
    if problem is Unsafe.OVERSIZED:
        return f"declares {info.file_size} bytes, over the {MAX_ENTRY_BYTES // 2**20} MiB limit per file"
    if problem is Unsafe.BOMB:
        return f"zip bomb: would unpack {info.compress_size} bytes to {info.file_size} (over {MAX_RATIO}:1)"
    return None if problem is None else problem.value


def _parts(name: str) -> list[str]:
    return [p for p in name.replace("\\", "/").split("/") if p not in ("", ".")]


class _Extractor:
    def __init__(self, out: Path, id_pattern: re.Pattern[str] | None) -> None:
        self.root = out.resolve()
        self.id_pattern = id_pattern
        self.students: dict[str, Student] = {}
        self.refused: list[Refusal] = []
        self.budget = _Budget()

    def student(self, top: str) -> tuple[Student, str]:
        sid, name, rest = identify(top, self.id_pattern)
        if sid not in self.students:
            key = _SAFE.sub("_", sid).strip("._")[:80] or "student"
            if key in {s.folder.name for s in self.students.values()}:
                key = f"{key}-{hashlib.sha256(sid.encode()).hexdigest()[:8]}"
            self.students[sid] = Student(sid, name, self.root / key)
            self.students[sid].folder.mkdir(parents=True, exist_ok=True)
        return self.students[sid], rest

    def write(self, student: Student, relative: list[str], data: bytes, origin: str, depth: int) -> None:
        if relative and relative[-1].lower().endswith(".zip") and depth < MAX_NESTING:
            self.nested(student, relative[:-1], data, origin, depth + 1)
            return
        target = student.folder.joinpath(*relative) if relative else student.folder / "submission"
        resolved = target.resolve()
        if not resolved.is_relative_to(student.folder.resolve()) or not resolved.is_relative_to(self.root):
            self.refused.append(Refusal(origin, "path escapes the folder", student.id))
            return
        resolved.parent.mkdir(parents=True, exist_ok=True)
        resolved.write_bytes(data)
        student.entries.append(origin)

    def nested(self, student: Student, prefix: list[str], data: bytes, origin: str, depth: int) -> None:
        try:
            with zipfile.ZipFile(io.BytesIO(data)) as archive:
                for info, name, payload in self.members(archive, origin, student.id):
                    if info.is_dir():
                        continue
                    self.write(student, prefix + _parts(name), payload, f"{origin}!{info.filename}", depth)
        except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, OSError, EOFError,
                UnicodeDecodeError, ValueError) as exc:
            self.refused.append(Refusal(origin, f"not a readable zip ({exc})", student.id))

    def members(self, archive: zipfile.ZipFile, origin: str, sid: str | None
                ) -> Iterator[tuple[zipfile.ZipInfo, str, bytes]]:
        """The safe file entries of a zip with their decoded names and contents; the rest refused."""
        for info in archive.infolist():
            where = f"{origin}!{info.filename}" if origin else info.filename
            name = _decoded_name(info)
            reason = "the name is not valid UTF-8 (undecodable)" if name is None else _reason(info, name)
            self.budget.entries += 1
            if reason is None and self.budget.entries > MAX_ENTRIES:
                reason = f"more than {MAX_ENTRIES} entries in the source"
            if reason is not None:
                self.refused.append(Refusal(where, reason, sid))
                continue
            assert name is not None
            if info.is_dir():
                yield info, name, b""  # an empty folder is still a student (whose submission is empty)
                continue
            with archive.open(info) as fh:
                data = fh.read(min(info.file_size, self.budget.left) + 1)  # never trust the header alone
            if len(data) > info.file_size or len(data) > self.budget.left:
                self.refused.append(Refusal(where, "unpacks to more bytes than it declares (a zip bomb?)", sid))
                continue
            self.budget.left -= len(data)
            yield info, name, data


def _from_zip(ex: _Extractor, source: Path) -> None:
    try:
        with zipfile.ZipFile(source) as archive:
            for info, name, data in ex.members(archive, "", None):
                parts = _parts(name)
                if info.is_dir() and parts:
                    ex.student(parts[0])
                elif parts:
                    _place(ex, parts, data, info.filename)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, UnicodeDecodeError, ValueError) as exc:
        ex.refused.append(Refusal(source.name, f"not a readable zip ({exc})"))


def _place(ex: _Extractor, parts: list[str], data: bytes, origin: str) -> None:
    student, rest = ex.student(parts[0])
    inner = parts[1:] if len(parts) > 1 else ([rest] if rest else [parts[0]])
    ex.write(student, inner, data, origin, 0)


def _from_folder(ex: _Extractor, source: Path) -> None:
    for top in sorted(source.iterdir()):
        if top.is_symlink():
            ex.refused.append(Refusal(top.name, "symbolic link"))
            continue
        if top.is_dir():
            student, _ = ex.student(_text_name(ex, top.name, top.name) or top.name)
            _walk(ex, student, top, [])
            continue
        name = _text_name(ex, top.name, top.name)
        if name is not None and (data := _read_file(ex, top, top.name, None)) is not None:
            _place(ex, [name], data, top.name)


def _text_name(ex: _Extractor, name: str, origin: str, sid: str | None = None) -> str | None:
    try:
        name.encode("utf-8")
    except UnicodeEncodeError:  # surrogate-escaped bytes that are not UTF-8
        ex.refused.append(Refusal(origin.encode("utf-8", "replace").decode(), "the name is not valid UTF-8", sid))
        return None
    problem = name_problem(name)
    if problem is not None:
        ex.refused.append(Refusal(origin, problem.value, sid))
        return None
    return name


def _read_file(ex: _Extractor, path: Path, origin: str, sid: str | None) -> bytes | None:
    size = path.stat().st_size
    if size > MAX_ENTRY_BYTES or size > ex.budget.left:
        ex.refused.append(Refusal(origin, f"{size} bytes, over the {MAX_ENTRY_BYTES // 2**20} MiB limit per file", sid))
        return None
    data = path.read_bytes()
    ex.budget.left -= len(data)
    return data


def _walk(ex: _Extractor, student: Student, folder: Path, relative: list[str]) -> None:
    for path in sorted(folder.iterdir()):
        origin = f"{student.folder.name}:{'/'.join([*relative, path.name])}"
        name = _text_name(ex, path.name, origin, student.id)
        if name is None:
            continue
        if path.is_symlink():
            ex.refused.append(Refusal(origin, "symbolic link", student.id))
        elif path.is_dir():
            _walk(ex, student, path, [*relative, name])
        elif path.is_file() and (data := _read_file(ex, path, origin, student.id)) is not None:
            ex.write(student, [*relative, name], data, origin, 0)


def extract(source: Path, out: Path, id_pattern: str | None = None) -> Extraction:
    """Unpack ``source`` (a folder or zip of per-student folders or files) into ``out/<student>/``.

    Args:
        source: the class's submissions, e.g. an LMS bulk download.
        out: the folder to unpack into; it is emptied first.
        id_pattern: a regular expression whose ``id`` group (or first group) is the student id in a
            top-level name; an optional ``name`` group is the display name.

    Returns:
        The students, ordered by id, and the entries refused with their reasons.
    """
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    ex = _Extractor(out, re.compile(id_pattern) if id_pattern else None)
    if source.is_dir():
        _from_folder(ex, source)
    else:
        _from_zip(ex, source)
    students = sorted(ex.students.values(), key=_order)
    return Extraction(students, ex.refused)


def _order(student: Student) -> tuple[bool, int, str]:
    numeric = student.id.isdigit()
    return (not numeric, int(student.id) if numeric else 0, student.id)


def content_hash(folder: Path) -> str:
    """The content hash (``grader.digest``) of a student's unpacked files, the cache key with the assignment."""
    return digest.content_hash((p.relative_to(folder).as_posix(), p.read_bytes())
                               for p in folder.rglob("*") if p.is_file())
