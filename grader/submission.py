"""What a student hands in, read as lighting programs: shader files, folders, zips and SHADERed projects."""

from __future__ import annotations

import codecs
import dataclasses
import io
import lzma
import os
import posixpath
import re
import zipfile
import zlib
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from types import MappingProxyType
from typing import Literal

from grader.errors import SubmissionError
from grader.glsl import declarations, stage_of, uses_variable
from grader.results import Message, Severity
from grader.sprj import Pass, Project, declared_uniforms, parse_project
from grader.zipsafe import MAX_RATIO, Unsafe, entry_problem, path_escapes

MAX_SOURCE_BYTES = 64 * 1024
MAX_PROGRAMS = 3
MAX_PROJECT_BYTES = 1024 * 1024
MAX_ARCHIVE_BYTES = 16 * 1024 * 1024  # the .zip file itself
MAX_UNPACKED_BYTES = 16 * 1024 * 1024  # the sum of the sizes a zip declares for its entries
MAX_FILES = 2000

FRAGMENT_SUFFIXES = (".frag.glsl", ".fs.glsl", ".fragmentshader", ".fragment", ".frag", ".fs", ".fsh", "ps.glsl")
VERTEX_SUFFIXES = (".vert.glsl", ".vertexshader", ".vertex", ".vert", ".vs", ".vsh", "vs.glsl")
# Names that do not say the stage by their ending: words of the name, else the code, tell it.
_UNKNOWN_STAGE_SUFFIXES = (".glsl", ".shader", ".hlsl")
_STAGE_WORDS = MappingProxyType({"frag": "fragment", "fragment": "fragment", "fs": "fragment", "ps": "fragment",
                                 "pixel": "fragment", "vert": "vertex", "vertex": "vertex", "vs": "vertex"})
_NAME_WORD = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+")
_ZIP_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, RuntimeError, EOFError,
               OSError, ValueError, zlib.error, lzma.LZMAError)
_EXPECTED = "a .frag, .fs or *PS.glsl file (or a SHADERed .sprj project)"

Kind = Literal["fragment", "vertex", "project", "archive", "unknown_stage", "other"]


@dataclass(frozen=True)
class SourceFile:
    """One shader source: its name relative to the submission root and its decoded text."""

    name: str
    text: str


@dataclass(frozen=True)
class ProgramSource:
    """One lighting program to grade: a vertex and a fragment shader plus .sprj system bindings."""

    name: str
    vertex: SourceFile
    fragment: SourceFile
    starter_vertex: bool = False
    bindings: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True)
class Submission:
    """The programs found in a submission, and notes on how they were found."""

    programs: tuple[ProgramSource, ...]
    notes: tuple[Message, ...]


@dataclass(frozen=True)
class _Entry:
    """One file of the submission; ``load(n)`` reads at most n bytes of it."""

    name: str
    size: int
    kind: Kind
    load: Callable[[int], bytes]
    origin: str


def load_submission(
    paths: Sequence[Path], starter_vertex: SourceFile, is_lighting_uniform: Callable[[str], bool]
) -> Submission:
    """Read shader files, folders, .zip archives and .sprj projects from disk as lighting programs.

    Args:
        paths: what the student handed in; a folder's and a zip's files are named relative to it.
        starter_vertex: the assignment's vertex shader, used for a fragment shader handed in alone.
        is_lighting_uniform: whether a uniform name belongs to the lighting interface (picks .sprj passes).

    Returns:
        The programs, ordered by name, and notes for the student.

    Raises:
        SubmissionError: the submission cannot be graded; the message says what to change.
    """
    entries: list[_Entry] = []
    for path in paths:
        entries.extend(_disk_entries(Path(path)))
    return _assemble(entries, starter_vertex, is_lighting_uniform)


def load_submission_bytes(
    files: Sequence[tuple[str, bytes]], starter_vertex: SourceFile, is_lighting_uniform: Callable[[str], bool]
) -> Submission:
    """Read uploaded files ``(name, content)`` as lighting programs; see ``load_submission``."""
    entries: list[_Entry] = []
    for raw_name, data in files:
        name = _upload_name(raw_name)
        kind = _kind(name)
        if kind == "archive":
            entries.extend(_zip_entries(name, data))
        elif kind in ("fragment", "vertex", "project", "unknown_stage"):
            entries.append(_Entry(name, len(data), kind, partial(_head, data), f"upload:{name}"))
        else:
            raise _not_a_shader(name)
    return _assemble(entries, starter_vertex, is_lighting_uniform)


def read_sources(files: Sequence[tuple[str, bytes]], names: Collection[str]) -> dict[str, SourceFile]:
    """The named sources among uploaded files (zips opened with the same checks), decoded but never
    scanned: what a stored result needs to show a graded program again."""
    pool: dict[str, _Entry] = {}
    for raw_name, data in files:
        name = _upload_name(raw_name)
        kind = _kind(name)
        found = _zip_entries(name, data) if kind == "archive" else [_Entry(name, len(data), kind,
                                                                           partial(_head, data), name)]
        pool.update((e.name, e) for e in found if e.name in names)
    return {name: _source(entry) for name, entry in pool.items()}


# Collecting the files.


def _kind(name: str) -> Kind:
    lower = name.lower()
    if lower.endswith(FRAGMENT_SUFFIXES):
        return "fragment"
    if lower.endswith(VERTEX_SUFFIXES):
        return "vertex"
    if lower.endswith(".sprj"):
        return "project"
    if lower.endswith(".zip"):
        return "archive"
    if lower.endswith(_UNKNOWN_STAGE_SUFFIXES):
        return "unknown_stage"
    return "other"


def _hidden(name: str) -> bool:
    return any(part.startswith(".") or part == "__MACOSX" for part in name.split("/"))


def _head(data: bytes, n: int) -> bytes:
    return data[:n]


def _read_disk(path: Path, n: int) -> bytes:
    try:
        with path.open("rb") as fh:
            return fh.read(n)
    except OSError as exc:
        raise SubmissionError(f"cannot read {path.name}: {exc.strerror}", file=path.name) from None


def _disk_entry(path: Path, name: str, kind: Kind | None = None) -> _Entry:
    try:
        size = path.lstat().st_size
        origin = str(path.resolve())
    except OSError as exc:
        raise SubmissionError(f"cannot read {name}: {exc.strerror}", file=name) from None
    return _Entry(name, size, kind or _kind(name), partial(_read_disk, path), origin)


def _disk_entries(path: Path) -> list[_Entry]:
    if not path.exists():
        raise SubmissionError(f"{path} does not exist: check the path you handed in", file=str(path))
    if path.is_dir():
        return _walk(path)
    kind = _kind(path.name)
    if kind == "archive":
        return _zip_entries(path.name, _read_disk(path, MAX_ARCHIVE_BYTES + 1))
    if kind == "project":
        return _project_files(path)
    if kind in ("fragment", "vertex", "unknown_stage"):
        return [_disk_entry(path, path.name)]
    raise _not_a_shader(path.name)


def _walk(root: Path) -> list[_Entry]:
    entries: list[_Entry] = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if not _hidden(d))
        for filename in sorted(f for f in filenames if not _hidden(f)):
            path = Path(dirpath) / filename
            # A symbolic link could point anywhere on the grading machine: never read through one.
            kind: Kind | None = "other" if path.is_symlink() else None
            entries.append(_disk_entry(path, path.relative_to(root).as_posix(), kind))
            if len(entries) > MAX_FILES:
                raise SubmissionError(
                    f"{root.name} holds more than {MAX_FILES} files: hand in only your shaders",
                    file=root.name,
                )
    return entries


def _project_files(path: Path) -> list[_Entry]:
    """A .sprj handed in on its own, plus the shader files it refers to."""
    project_entry = _disk_entry(path, path.name)
    project = parse_project(_load(project_entry, MAX_PROJECT_BYTES), path.name)
    entries = [project_entry]
    for p in project.passes:
        for ref in p.shaders:
            name = project.resolve(ref.path) if ref.path else None
            if name is not None and (path.parent / name).is_file():
                entries.append(_disk_entry(path.parent / name, name))
    return entries


def _upload_name(raw: str) -> str:
    parts = [p for p in raw.replace("\\", "/").split("/") if p not in ("", ".")]
    if not parts:
        raise SubmissionError("an uploaded file has no name")
    if path_escapes(raw) is not None:
        return parts[-1]
    return "/".join(parts)


def _zip_entries(zip_name: str, data: bytes) -> list[_Entry]:
    if len(data) > MAX_ARCHIVE_BYTES:
        raise SubmissionError(
            f"{zip_name} is over {MAX_ARCHIVE_BYTES // 2**20} MiB; zip only your shader and project files",
            file=zip_name,
        )
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            infos = archive.infolist()
            _check_archive(zip_name, infos)
            return [_zip_entry(archive, info, zip_name) for info in infos if not info.is_dir()]
    except _ZIP_ERRORS as exc:
        raise SubmissionError(
            f"{zip_name} is not a readable zip archive ({exc}); create the zip again", file=zip_name
        ) from None


def _check_archive(zip_name: str, infos: list[zipfile.ZipInfo]) -> None:
    if len(infos) > MAX_FILES:
        raise SubmissionError(f"{zip_name} holds more than {MAX_FILES} files", file=zip_name)
    for info in infos:
        problem = entry_problem(info)
        if problem in (Unsafe.ABSOLUTE, Unsafe.ESCAPES):
            raise SubmissionError(
                f"{zip_name} contains the unsafe entry {info.filename!r} (an absolute path or '..'); "
                "zip the folder with its files inside it",
                file=zip_name,
            )
        if problem is Unsafe.CONTROL:
            raise SubmissionError(
                f"{zip_name} contains the entry {info.filename!r}, whose name has control characters; "
                "rename the file and zip it again",
                file=zip_name,
            )
        if problem is Unsafe.SYMLINK:
            raise SubmissionError(
                f"{zip_name} contains the symbolic link {info.filename!r}; zip the real files instead",
                file=zip_name,
            )
        if problem is Unsafe.ENCRYPTED:
            raise SubmissionError(
                f"{zip_name} is password-protected; zip it without a password", file=zip_name
            )
        if problem is Unsafe.BOMB:
            raise SubmissionError(
                f"{zip_name} looks like a zip bomb: {info.filename} would unpack from {info.compress_size} "
                f"to {info.file_size} bytes (over {MAX_RATIO}:1); zip only your shader files",
                file=zip_name,
            )
    total = sum(info.file_size for info in infos)
    if total > MAX_UNPACKED_BYTES:
        raise SubmissionError(
            f"{zip_name} would unpack to {total / 2**20:.1f} MiB, over the {MAX_UNPACKED_BYTES // 2**20} MiB "
            "limit (a zip bomb?); zip only your shader and project files",
            file=zip_name,
        )


def _zip_entry(archive: zipfile.ZipFile, info: zipfile.ZipInfo, zip_name: str) -> _Entry:
    name = "/".join(p for p in info.filename.replace("\\", "/").split("/") if p not in ("", "."))
    kind = _kind(name)
    cap = MAX_PROJECT_BYTES if kind == "project" else MAX_SOURCE_BYTES
    data = b""
    # Read now (a project may name any file); the archive's declared sizes were checked above.
    if not _hidden(name) and kind != "archive" and info.file_size <= cap:
        with archive.open(info) as fh:
            data = fh.read(cap + 1)  # never trust the declared size alone
    origin = f"{zip_name}!{info.filename}"
    return _Entry(name, max(info.file_size, len(data)), kind, partial(_head, data), origin)


def _not_a_shader(name: str) -> SubmissionError:
    return SubmissionError(
        f"{name} is not a shader: hand in .frag/.vert (or *PS.glsl/*VS.glsl) files, a folder, "
        "a .zip or a SHADERed .sprj project",
        file=name,
    )


def _unknown_stage_hint(name: str, why: str | None = None) -> str:
    if name.lower().endswith(".hlsl"):
        return "this is HLSL (SHADERed's default language); the exercise is graded in GLSL (#version 330+)"
    because = f" ({why})" if why else ""
    return (
        f"cannot tell whether this is a vertex or a fragment shader{because}; "
        "name it .vert/.frag or *VS.glsl/*PS.glsl"
    )


def _name_words(name: str) -> list[str]:
    """``shaders/PhongFrag_v2.glsl`` -> ``["phong", "frag", "v", "2"]`` (the extension left out)."""
    base = posixpath.basename(name)
    stem = base[: base.rfind(".")] if "." in base else base
    return [w.lower() for w in _NAME_WORD.findall(stem)]


def _stage_from_name(name: str) -> str | None:
    stages = {_STAGE_WORDS[w] for w in _name_words(name) if w in _STAGE_WORDS}
    return stages.pop() if len(stages) == 1 else None


def _with_stage(entry: _Entry, notes: list[Message], undetermined: dict[str, str]) -> _Entry:
    """A file whose ending does not say the stage, as the vertex or fragment shader its name's words
    (``phong_frag.glsl``) or else its code shows, with a note saying which and why; left unknown (the
    reason in ``undetermined``) when neither tells."""
    if entry.name.lower().endswith(".hlsl"):
        return entry
    stage = _stage_from_name(entry.name)
    if stage is not None:
        why = f"its name says {'vertex' if stage == 'vertex' else 'fragment'}"
    else:
        try:
            guess = stage_of(_source(entry).text)
        except SubmissionError as exc:
            undetermined[entry.name] = exc.text
            return entry
        if guess.stage is None:
            undetermined[entry.name] = guess.reason
            return entry
        stage, why = guess.stage, guess.reason
    _note(notes, "info", f"{entry.name} was read as a {stage} shader: {why}", entry.name)
    return dataclasses.replace(entry, kind="vertex" if stage == "vertex" else "fragment")


# Reading the files.


def _load(entry: _Entry, limit: int) -> bytes:
    data = b"" if entry.size > limit else entry.load(limit + 1)
    if entry.size > limit or len(data) > limit:
        size = max(entry.size, len(data))
        what = "a project file" if entry.kind == "project" else "a shader source"
        raise SubmissionError(
            f"{entry.name} is {size / 1024:.1f} KiB; {what} may be at most {limit // 1024} KiB",
            file=entry.name,
        )
    return data


def _source(entry: _Entry) -> SourceFile:
    data = _load(entry, MAX_SOURCE_BYTES)
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        raise SubmissionError(f"{entry.name} is saved as UTF-16; save it as UTF-8", file=entry.name)
    data = data.removeprefix(codecs.BOM_UTF8)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise SubmissionError(
            f"{entry.name} is not UTF-8 text (byte 0x{data[exc.start]:02x} on line {line}); save it as UTF-8",
            file=entry.name,
            line=line,
        ) from None
    if "\x00" in text:
        raise SubmissionError(f"{entry.name} is not a text file", file=entry.name)
    # GLSL counts CR, LF and CRLF each as one line break, so line numbers are unchanged.
    return SourceFile(entry.name, text.replace("\r\n", "\n").replace("\r", "\n"))


# Building the programs.


def _note(notes: list[Message], severity: Severity, text: str, file: str | None = None) -> None:
    notes.append(Message(severity=severity, text=text, file=file))


def _listing(names: Sequence[str], most: int = 10) -> str:
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def _assemble(
    entries: list[_Entry], starter: SourceFile, is_lighting: Callable[[str], bool]
) -> Submission:
    pool = _pool(entries)
    notes: list[Message] = []
    programs: list[ProgramSource] = []
    used: set[str] = set()
    for entry in sorted((e for e in pool.values() if e.kind == "project"), key=lambda e: e.name):
        programs.extend(_project_programs(entry, pool, starter, is_lighting, used, notes))
    undetermined: dict[str, str] = {}
    loose = [e for e in pool.values() if e.name not in used]
    has_project = any(e.kind == "project" for e in pool.values())
    if not has_project:  # beside a project, its passes say what is graded
        loose = [_with_stage(e, notes, undetermined) if e.kind == "unknown_stage" else e for e in loose]
    fragments = [e for e in loose if e.kind == "fragment"]
    vertices = [e for e in loose if e.kind == "vertex"]
    hlsl = sorted(e.name for e in loose if e.kind == "unknown_stage" and e.name.lower().endswith(".hlsl"))
    if vertices and not fragments and not programs and hlsl:
        raise SubmissionError(
            f"{hlsl[0]} is HLSL (SHADERed's default language), which this exercise does not grade, so beside "
            f"the vertex shader {_listing([v.name for v in vertices])} there is no fragment shader: write the "
            f"pixel shader in GLSL as {posixpath.splitext(posixpath.basename(hlsl[0]))[0]}.frag (`#version 330 "
            "core`, `out vec4` for the colour instead of SV_Target, vec3/vec4 instead of float3/float4, plain "
            "uniforms instead of a cbuffer)",
            file=hlsl[0],
        )
    if vertices and not fragments and not programs:
        raise SubmissionError(
            f"found the vertex shader {_listing([v.name for v in vertices])} but no fragment shader: "
            f"add {_EXPECTED}",
            file=vertices[0].name,
        )
    programs.extend(_lighting_only(_pair(fragments, vertices, starter, notes), is_lighting, notes))
    for entry in sorted((e for e in loose if e.kind == "unknown_stage"), key=lambda e: e.name):
        hint = _unknown_stage_hint(entry.name, undetermined.get(entry.name))
        if has_project and not entry.name.lower().endswith(".hlsl"):
            hint = "no pass of the SHADERed project uses it"
        _note(notes, "warning", f"{entry.name} was not graded: {hint}", entry.name)
    ignored = sorted(e.name for e in loose if e.kind in ("other", "archive"))
    if not programs:
        raise _nothing_to_grade(loose, notes, undetermined)
    if ignored:
        _note(notes, "info", f"ignored {len(ignored)} file(s) that are not shaders: {_listing(ignored)}")
    programs = _unique_names(sorted(programs, key=lambda p: (p.name, p.fragment.name)))
    if len(programs) > MAX_PROGRAMS:
        raise SubmissionError(
            f"found {len(programs)} lighting programs ({', '.join(p.name for p in programs)}); "
            f"hand in at most {MAX_PROGRAMS}: remove the extra shaders or switch extra passes off in SHADERed"
        )
    return Submission(tuple(programs), tuple(notes))


def _nothing_to_grade(loose: list[_Entry], notes: list[Message], undetermined: Mapping[str, str]
                      ) -> SubmissionError:
    projects = [e.name for e in loose if e.kind == "project"]
    if projects:
        why = "; ".join(n.text for n in notes if n.file in projects) or "it has no shader pass"
        return SubmissionError(f"{', '.join(projects)}: nothing to grade: {why}", file=projects[0])
    unknown = [e for e in loose if e.kind == "unknown_stage"]
    if unknown:
        name = unknown[0].name
        return SubmissionError(f"{name}: {_unknown_stage_hint(name, undetermined.get(name))}", file=name)
    found = sorted(e.name for e in loose)
    hint = f"; found {_listing(found)}" if found else "; the submission is empty"
    return SubmissionError(f"no fragment shader found: expected {_EXPECTED}{hint}")


def _pool(entries: list[_Entry]) -> dict[str, _Entry]:
    pool: dict[str, _Entry] = {}
    origins: set[str] = set()
    for entry in entries:
        if entry.origin in origins or _hidden(entry.name):
            continue
        if entry.name in pool:
            raise SubmissionError(f"two files are named {entry.name}; rename one of them", file=entry.name)
        origins.add(entry.origin)
        pool[entry.name] = entry
    return pool


def _stem(name: str) -> str:
    """The name without its stage: ``phong.frag``, ``PhongPS.glsl`` and ``phong_frag.glsl`` are all ``phong``."""
    base = posixpath.basename(name).lower()
    for suffix in FRAGMENT_SUFFIXES + VERTEX_SUFFIXES:
        if base.endswith(suffix):
            return base[: -len(suffix)].rstrip("._-")
    return "_".join(w for w in _name_words(name) if w not in _STAGE_WORDS)


def _pair(
    fragments: list[_Entry], vertices: list[_Entry], starter: SourceFile, notes: list[Message]
) -> list[ProgramSource]:
    programs: list[ProgramSource] = []
    paired: set[str] = set()
    sources: dict[str, SourceFile] = {}

    def read(entry: _Entry) -> SourceFile:
        if entry.name not in sources:
            sources[entry.name] = _source(entry)
        return sources[entry.name]

    for frag in sorted(fragments, key=lambda e: e.name):
        fragment = _source(frag)
        vertex, why = _vertex_for(frag, fragment, fragments, vertices, starter, read)
        if vertex is None:
            programs.append(ProgramSource(frag.name, starter, fragment, starter_vertex=True))
            _note(notes, "info", f"{frag.name} came without a vertex shader, so the assignment's starter vertex "
                  f"shader ({starter.name}) was used{why}", frag.name)
            continue
        paired.add(vertex.name)
        programs.append(ProgramSource(frag.name, read(vertex), fragment))
        if why:
            _note(notes, "info", f"{frag.name} has no vertex shader of its own name, so it was paired with "
                  f"{vertex.name}{why}", frag.name)
    for vert in sorted(v.name for v in vertices if v.name not in paired):
        _note(notes, "warning", f"{vert} was not used: no fragment shader has the same name", vert)
    return programs


def _vertex_for(frag: _Entry, fragment: SourceFile, fragments: list[_Entry], vertices: list[_Entry],
                starter: SourceFile, read: Callable[[_Entry], SourceFile]) -> tuple[_Entry | None, str]:
    """The vertex shader for a fragment shader (None: the starter) and, unless it has the fragment's own
    name, why it was chosen.

    The same name wins; then a vertex shader whose outputs are the fragment's inputs (names and types);
    then the only vertex shader present.  A vertex shader named like another fragment shader
    (marker.vert beside marker.frag) is passed over for the starter when only the starter fits.
    """
    same = [v for v in vertices if _stem(v.name) == _stem(frag.name)]
    if len(same) > 1:
        same = [v for v in same if posixpath.dirname(v.name) == posixpath.dirname(frag.name)]
    if len(same) > 1:
        raise _ambiguous(frag, same, "")
    if same:
        return same[0], ""
    if not vertices:
        return None, ""
    inputs = _inputs(fragment)
    serving = [v for v in vertices if _serves(read(v), inputs)]
    claimed = {v.name for v in vertices if any(_stem(v.name) == _stem(f.name) for f in fragments)}
    free = [v for v in vertices if v.name not in claimed]
    only = ", the only vertex shader" if len(vertices) == 1 else ""
    matching = f" (its outputs match this shader's inputs {_shown(inputs)})" if inputs else ""
    if len(serving) == 1:
        return serving[0], only + matching
    if len(serving) > 1:
        unclaimed = [v for v in serving if v.name not in claimed]
        if len(unclaimed) == 1:
            return unclaimed[0], matching
        raise _ambiguous(frag, unclaimed or serving, "")
    mismatch = f" (its outputs do not match this shader's inputs {_shown(inputs)})"
    if not free and _serves(starter, inputs):
        return None, f": no vertex shader of the submission writes its inputs {_shown(inputs)}"
    if len(free) > 1:
        raise _ambiguous(frag, free, f" (none writes its inputs {_shown(inputs)})")
    if free:
        return free[0], only + mismatch
    return (vertices[0], only + mismatch) if len(vertices) == 1 else (None, "")


def _inputs(fragment: SourceFile) -> dict[str, str]:
    """The fragment shader's inputs that its code reads: name -> type."""
    return {d.name: d.type for d in declarations(fragment.text) if d.qualifier in ("in", "varying")
            and uses_variable(fragment.text, d.name, d.line)}


def _serves(vertex: SourceFile, inputs: Mapping[str, str]) -> bool:
    outputs = {d.name: d.type for d in declarations(vertex.text) if d.qualifier in ("out", "varying")}
    return all(outputs.get(name) == type_ for name, type_ in inputs.items())


def _shown(inputs: Mapping[str, str]) -> str:
    return ", ".join(f"`{type_} {name}`" for name, type_ in inputs.items())


def _ambiguous(frag: _Entry, candidates: list[_Entry], why: str) -> SubmissionError:
    return SubmissionError(
        f"cannot tell which vertex shader goes with {frag.name}: found "
        f"{_listing(sorted(v.name for v in candidates))}{why}; give the pair the same name "
        "(phong.frag with phong.vert, or PhongPS.glsl with PhongVS.glsl)",
        file=frag.name,
    )


def _lighting_only(programs: list[ProgramSource], is_lighting: Callable[[str], bool], notes: list[Message]
                   ) -> list[ProgramSource]:
    """Without the helper programs (a light marker: no lighting uniform declared) when there are lighting
    programs beside them, as for the passes of a SHADERed project."""
    def lights(p: ProgramSource) -> bool:
        texts = [p.fragment.text] + ([] if p.starter_vertex else [p.vertex.text])
        return any(is_lighting(u) for text in texts for u in declared_uniforms(text))

    lighting = [p for p in programs if lights(p)]
    helpers = [p for p in programs if not lights(p)]
    if not lighting or not helpers:
        return programs
    which = ", ".join(p.fragment.name for p in helpers)
    _note(notes, "info", f"skipped {which}: no lighting uniform is declared there (a light marker?)",
          helpers[0].fragment.name)
    return lighting


def _unique_names(programs: list[ProgramSource]) -> list[ProgramSource]:
    """Drop exact duplicates (a project saved twice) and give the rest distinct names."""
    out: list[ProgramSource] = []
    seen: set[str] = set()
    for p in programs:
        if any((p.vertex, p.fragment, dict(p.bindings)) == (q.vertex, q.fragment, dict(q.bindings)) for q in out):
            continue
        name, count = p.name, 1
        while name in seen:
            count += 1
            name = f"{p.name} ({p.fragment.name})" if count == 2 else f"{p.name} ({p.fragment.name}, {count})"
        seen.add(name)
        out.append(p if name == p.name else dataclasses.replace(p, name=name))
    return out


def _require(project: Project, pass_: Pass, path: str, pool: Mapping[str, _Entry]) -> _Entry:
    name = project.locate(path, pool.keys())
    if name is not None and name in pool:
        return pool[name]
    where = project.resolve(path)
    fix = f"include it as {where}" if where else "keep the shaders in the project's folder and save again"
    raise SubmissionError(
        f"pass {pass_.name!r} of {project.name} uses the shader {path}, which is not in the "
        f"submission; {fix}",
        file=project.name,
    )


def _project_programs(
    entry: _Entry,
    pool: Mapping[str, _Entry],
    starter: SourceFile,
    is_lighting: Callable[[str], bool],
    used: set[str],
    notes: list[Message],
) -> list[ProgramSource]:
    project = parse_project(_load(entry, MAX_PROJECT_BYTES), entry.name)
    candidates: list[tuple[ProgramSource, bool]] = []
    for p in project.passes:
        used.update(n for s in p.shaders if s.path and (n := project.locate(s.path, pool.keys())))
        found = _pass_program(project, p, pool, starter, is_lighting, notes)
        if found is not None:
            candidates.append(found)
    lighting = [program for program, is_lit in candidates if is_lit]
    helpers = [repr(program.name) for program, is_lit in candidates if not is_lit]
    if lighting and helpers:
        which = f"pass {helpers[0]}" if len(helpers) == 1 else f"passes {', '.join(helpers)}"
        _note(notes, "info", f"skipped the helper {which} of {entry.name}: no lighting uniforms are declared "
              "there (a light marker?)", entry.name)
    elif candidates and not lighting:
        _note(notes, "info", f"no pass of {entry.name} declares a lighting uniform, so every pass is graded",
              entry.name)
    return lighting or [program for program, _ in candidates]


def _pass_program(
    project: Project,
    p: Pass,
    pool: Mapping[str, _Entry],
    starter: SourceFile,
    is_lighting: Callable[[str], bool],
    notes: list[Message],
) -> tuple[ProgramSource, bool] | None:
    """The pass as a program and whether it does lighting, or None (with a note) if it is skipped."""
    vs, ps, others = p.shader("vs"), p.shader("ps"), p.extra_stages()
    skip = p.skip_reason()
    if skip is not None or ps is None:
        _note(notes, "info", f"skipped pass {p.name!r} of {project.name}: {skip}", project.name)
        return None
    fragment = _source(_require(project, p, ps.path, pool))
    vertex = _source(_require(project, p, vs.path, pool)) if vs else starter
    if vs is None:
        _note(notes, "info", f"pass {p.name!r} of {project.name} has no vertex shader, so the assignment's "
              f"starter vertex shader ({starter.name}) was used", project.name)
    if others:
        _note(notes, "warning", f"pass {p.name!r} of {project.name}: its {', '.join(others)} shader is not "
              "graded, only its vertex and pixel shaders", project.name)
    uniforms = [*declared_uniforms(fragment.text), *(v.name for v in p.variables)]
    if vs is not None:
        uniforms.extend(declared_uniforms(vertex.text))
    program = ProgramSource(p.name, vertex, fragment, vs is None, MappingProxyType(p.bindings()))
    return program, any(is_lighting(u) for u in uniforms)
