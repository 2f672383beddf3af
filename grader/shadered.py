"""SHADERed projects: one check of a graded submission (the student's shaders, that check's uniform values
and camera) so the student reproduces the check where they work, and the assignment's starter preset (the
starter shaders with the published default values).

The ``.sprj`` layout follows SHADERed's project format (dfranx/SHADERed, ``ProjectParser``): one shader
pass, literal ``<row><value>`` rows for values (one row per matrix row), ``system=`` for values SHADERed
computes itself.
"""

from __future__ import annotations

import io
import json
import posixpath
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from grader.assignment import Assignment, Check
from grader.errors import SubmissionError
from grader.glsl import declarations
from grader.interface import is_lighting_uniform
from grader.render import scene_matrices
from grader.results import CheckResult, GradeResult
from grader.submission import ProgramSource, SourceFile, load_submission_bytes, read_sources

# GLSL uniform types -> SHADERed variable types.
_TYPES = {"float": "float", "vec2": "float2", "vec3": "float3", "vec4": "float4", "mat3": "float3x3",
          "mat4": "float4x4", "int": "int", "bool": "bool"}
_COMPONENTS = {"float": 1, "vec2": 2, "vec3": 3, "vec4": 4}
# Quantity ids of the transforms SHADERed computes, used when the check's scene is not known here.
_SYSTEM = {"matVP": "ViewProjection", "matGeo": "GeometryTransform", "matView": "View", "matProj": "Projection"}
_GEOMETRY = {"uv_sphere": "Sphere", "icosphere": "Sphere", "plane": "Plane"}  # SHADERed has no torus


class NotReproducible(LookupError):
    """The check cannot be exported (no such task or check, or no graded program for it); a 404."""


@dataclass(frozen=True)
class Project:
    """The zip's name and bytes."""

    filename: str
    content: bytes


def _program(files: Sequence[tuple[str, bytes]], assignment: Assignment, graded: dict[str, Any]) -> ProgramSource:
    """The graded program's sources, found by the file names its result recorded (no scan of the code)."""
    starter = SourceFile(assignment.starter_vertex_name, assignment.starter_vertex_source)
    if "fragment" not in graded:  # a result stored before the names were recorded: read the submission again
        return _program_from_submission(files, assignment, graded["name"], starter)
    names = [graded["fragment"]] + ([] if graded.get("starter_vertex") else [graded["vertex"]])
    try:
        sources = read_sources(list(files), names)
    except SubmissionError as exc:
        raise NotReproducible(f"the submission's files cannot be read: {exc.text}") from None
    if any(name not in sources for name in names):
        raise NotReproducible(f"program {graded['name']!r} is not in the stored files")
    vertex = starter if graded.get("starter_vertex") else sources[graded["vertex"]]
    return ProgramSource(graded["name"], vertex, sources[graded["fragment"]], bool(graded.get("starter_vertex")))


def _program_from_submission(files: Sequence[tuple[str, bytes]], assignment: Assignment, name: str,
                             starter: SourceFile) -> ProgramSource:
    try:
        submission = load_submission_bytes(list(files), starter, lambda n: is_lighting_uniform(assignment, n))
    except SubmissionError as exc:
        raise NotReproducible(f"the submission's files cannot be read: {exc.text}") from None
    found = next((p for p in submission.programs if p.name == name), None)
    if found is None:
        raise NotReproducible(f"program {name!r} is not in the stored files")
    return found


@dataclass(frozen=True)
class _Situation:
    """What a project sets up: the scene by name, the uniform values by quantity id, the camera position."""

    scene: str
    uniforms: Mapping[str, Any]
    camera: Sequence[float]


def _check_of(assignment: Assignment, task_id: str, check: CheckResult) -> Check | None:
    """The assignment's check behind a document's check (None when the assignment has changed since)."""
    task = next((t for t in assignment.tasks if t.id == task_id), None)
    if task is None:
        return None
    return next((c for c in task.checks if c.name == check.name and c.scene.name == check.scene), None)


def _values(parent: ET.Element, values: Sequence[float], per_row: int) -> None:
    for start in range(0, len(values), per_row):
        row = ET.SubElement(parent, "row")
        for value in values[start:start + per_row]:
            ET.SubElement(row, "value").text = f"{float(value):.7g}"


def _variable(variables: ET.Element, kind: str, name: str, system: str | None = None) -> ET.Element:
    attributes = {"type": kind, "name": name} | ({"system": system} if system else {})
    return ET.SubElement(variables, "variable", attributes)


def _variables(pass_: ET.Element, program: ProgramSource, bindings: dict[str, str], assignment: Assignment,
               situation: _Situation, source: Check | None, system_camera: bool = False) -> None:
    declared = {d.name: d.type for text in (program.vertex.text, program.fragment.text)
                for d in declarations(text) if d.qualifier == "uniform"}
    matrices = scene_matrices(source.scene) if source is not None else None
    variables = ET.SubElement(pass_, "variables")
    for name, qid in sorted(bindings.items()):
        quantity = assignment.quantity(qid)
        role = quantity.role
        glsl = declared.get(name, quantity.type)
        kind = _TYPES.get(glsl, "float4")
        if role == "texture":  # bound as a project object (see _textures), not a variable
            continue
        if role == "matrix":
            if matrices is not None and (quantity.matrix or qid) in matrices:
                matrix = matrices[quantity.matrix or qid]
                _values(_variable(variables, kind, name), [float(v) for v in matrix.flatten()], matrix.shape[1])
            else:
                _variable(variables, kind, name, _SYSTEM.get(qid, "ViewProjection"))
            continue
        if role == "camera" and system_camera:  # SHADERed's own camera, which the student may orbit
            _variable(variables, kind, name, "CameraPosition" if glsl == "vec4" else "CameraPosition3")
            continue
        if role == "camera":
            value: list[float] = [float(v) for v in situation.camera]
        else:
            raw = situation.uniforms.get(qid)
            if raw is None:
                continue
            value = [float(v) for v in (raw if isinstance(raw, list) else [raw])]
        size = _COMPONENTS.get(glsl, len(value))
        value = (value + [1.0 if role in ("position", "color", "camera") else 0.0] * size)[:size]
        _values(_variable(variables, kind, name), value, size)


def _samplers(program: ProgramSource, bindings: dict[str, str], assignment: Assignment) -> list[tuple[str, str]]:
    """(uniform, texture quantity) of the program's samplers that read a texture quantity, in the order they
    are declared (vertex shader first), which is the slot order of the project's texture bindings."""
    names = [d.name for text in (program.vertex.text, program.fragment.text) for d in declarations(text)
             if d.qualifier == "uniform" and d.type.startswith("sampler")]
    return [(n, bindings[n]) for n in dict.fromkeys(names)
            if n in bindings and assignment.quantity(bindings[n]).role == "texture"]


def _textures(project: ET.Element, pass_name: str, program: ProgramSource, bindings: dict[str, str],
              assignment: Assignment, situation: _Situation) -> dict[str, bytes]:
    """The ``<objects>`` texture entries bound to the pass's slots; the image files to ship, by path."""
    objects = ET.SubElement(project, "objects")
    by_texture: dict[str, list[int]] = {}
    for slot, (_, qid) in enumerate(_samplers(program, bindings, assignment)):
        tid = situation.uniforms.get(qid)
        if isinstance(tid, str) and any(t.id == tid for t in assignment.textures):
            by_texture.setdefault(tid, []).append(slot)
    files = {}
    for tid, slots in by_texture.items():
        texture = assignment.texture(tid)
        path = f"textures/{texture.path.name}"
        mipmaps = "_MipmapLinear" if texture.mipmaps else ""
        filter_ = "Linear" if texture.filter == "linear" else "Nearest"
        wrap = "Repeat" if texture.wrap == "repeat" else "ClampToEdge"
        node = ET.SubElement(objects, "object", {"type": "texture", "path": path, "vflip": "false",
                                                 "min_filter": filter_ + mipmaps, "mag_filter": filter_,
                                                 "wrap_s": wrap, "wrap_t": wrap})
        for slot in slots:
            ET.SubElement(node, "bind", slot=str(slot), name=pass_name)
        files[path] = texture.path.read_bytes()
    return files


def _sprj(program: ProgramSource, paths: tuple[str, str], bindings: dict[str, str], assignment: Assignment,
          situation: _Situation, source: Check | None, system_camera: bool = False) -> tuple[bytes, dict[str, bytes]]:
    """The project file and the texture files it names."""
    project = ET.Element("project", version="2")
    pipeline = ET.SubElement(project, "pipeline")
    pass_ = ET.SubElement(pipeline, "pass", name=program.name, type="shader", active="true")
    ET.SubElement(pass_, "shader", type="vs", path=paths[0], entry="main")
    ET.SubElement(pass_, "shader", type="ps", path=paths[1], entry="main")
    ET.SubElement(pass_, "rendertexture")
    items = ET.SubElement(pass_, "items")
    item = ET.SubElement(items, "item", name=situation.scene, type="geometry")
    mesh = source.scene.mesh_type if source is not None else "uv_sphere"
    ET.SubElement(item, "type").text = _GEOMETRY.get(mesh, "Sphere")
    radius = dict(source.scene.mesh_params).get("radius", 1.0) if source is not None else 1.0
    for axis in ("width", "height", "depth"):
        ET.SubElement(item, axis).text = f"{float(radius):g}"
    ET.SubElement(pass_, "itemvalues")
    _variables(pass_, program, bindings, assignment, situation, source, system_camera)
    ET.SubElement(pass_, "macros")
    files = _textures(project, program.name, program, bindings, assignment, situation)
    for empty in ("cameras", "settings"):
        ET.SubElement(project, empty)
    ET.indent(project)
    data: bytes = ET.tostring(project, encoding="utf-8", xml_declaration=True)
    return data, files


def check_project(files: Sequence[tuple[str, bytes]], document: dict[str, Any], assignment: Assignment,
                  task_id: str, index: int) -> Project:
    """The zip of check ``index`` (1-based, as the feedback images are numbered) of ``task_id``."""
    result = GradeResult.from_json(document)
    task = next((t for t in result.tasks if t.id == task_id), None)
    if task is None:
        raise NotReproducible(f"no task {task_id!r} in this result")
    if not 1 <= index <= len(task.checks):
        raise NotReproducible(f"task {task_id!r} has {len(task.checks)} checks; there is no check {index}")
    graded = next((p for p in result.programs if p["name"] == task.program), None)
    if task.program is None or graded is None:
        raise NotReproducible(f"no program of this submission was graded on task {task_id!r}")
    check = task.checks[index - 1]
    program = _program(files, assignment, graded)
    paths = (f"shaders/{posixpath.basename(program.vertex.name)}",
             f"shaders/{posixpath.basename(program.fragment.name)}")
    source = _check_of(assignment, task_id, check)
    stem = f"{task_id}-{index:02d}"
    situation = _Situation(check.scene, check.uniforms, check.camera["position"])
    sprj, textures = _sprj(program, paths, dict(graded["bindings"]), assignment, situation, source)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(f"{stem}.sprj", sprj)
        for path, content in textures.items():
            archive.writestr(path, content)
        archive.writestr(paths[0], program.vertex.text)
        archive.writestr(paths[1], program.fragment.text)
        archive.writestr("check.json", json.dumps({"task": task_id, **check.to_json()}, indent=2) + "\n")
    return Project(f"{stem}.zip", buffer.getvalue())


def starter_project(assignment: Assignment) -> Project:
    """The starter shaders in a SHADERed project whose variables hold the published default values; the
    transforms and the camera position are SHADERed's own system values."""
    vertex = SourceFile(assignment.starter_vertex_name, assignment.starter_vertex_source)
    fragment = SourceFile(assignment.starter_fragment_name or "starter.frag",
                          assignment.starter_fragment_source or _BLACK)
    program = ProgramSource("starter", vertex, fragment)
    paths = (f"shaders/{posixpath.basename(vertex.name)}", f"shaders/{posixpath.basename(fragment.name)}")
    declared = {d.name for text in (vertex.text, fragment.text) for d in declarations(text) if d.qualifier == "uniform"}
    bindings = {q.id: q.id for q in assignment.quantities if q.id in declared}
    defaults = {qid: values if isinstance(values, str) else list(values) for qid, values in assignment.defaults}
    situation = _Situation("sphere", defaults, (0.0, 0.0, 4.0))
    sprj, textures = _sprj(program, paths, bindings, assignment, situation, None, system_camera=True)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(f"{assignment.id}.sprj", sprj)
        for path, content in textures.items():
            archive.writestr(path, content)
        archive.writestr(paths[0], vertex.text)
        archive.writestr(paths[1], fragment.text)
    return Project(f"{assignment.id}-starter.zip", buffer.getvalue())


_BLACK = "#version 330 core\nout vec4 outColor;\nvoid main() { outColor = vec4(0.0, 0.0, 0.0, 1.0); }\n"
