"""SHADERed project files (``.sprj``): their passes, shader paths and system-bound variables."""

from __future__ import annotations

import posixpath
import re
import xml.etree.ElementTree as ET
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from grader.errors import SubmissionError
from grader.glsl import declared_uniform_names

# SHADERed's system values that are quantities of the lighting interface. Others (Time, ...) are ignored.
SYSTEM_QUANTITIES: Mapping[str, str] = MappingProxyType(
    {
        "ViewProjection": "matVP",
        "GeometryTransform": "matGeo",
        "CameraPosition3": "camera_pos",
        "View": "matView",
        "Projection": "matProj",
    }
)



@dataclass(frozen=True)
class ShaderRef:
    """One ``<shader>`` of a pass: its stage (``vs``, ``ps``, ``gs``, ...) and path as written."""

    stage: str
    path: str
    used: bool = True


@dataclass(frozen=True)
class Variable:
    """One ``<variable>`` of a pass."""

    name: str
    type: str
    system: str | None


@dataclass(frozen=True)
class Pass:
    """One ``<pass>`` of the pipeline."""

    name: str
    kind: str
    active: bool
    shaders: tuple[ShaderRef, ...]
    variables: tuple[Variable, ...]

    def shader(self, stage: str) -> ShaderRef | None:
        """The pass's shader of this stage, if it has one in use."""
        return next((s for s in self.shaders if s.stage == stage and s.used and s.path), None)

    def extra_stages(self) -> list[str]:
        """Stages in use besides the vertex and pixel shaders (gs, tcs, tes), which are not graded."""
        return sorted({s.stage for s in self.shaders if s.used and s.path and s.stage not in ("vs", "ps")})

    def skip_reason(self) -> str | None:
        """Why this pass cannot be a program, or None if it can."""
        if self.kind != "shader":
            return f"it is a {self.kind} pass, not a shader pass"
        if not self.active:
            return "it is switched off (inactive)"
        if self.shader("ps") is None:
            others = self.extra_stages()
            return "it has no pixel (fragment) shader" + (f", only {', '.join(others)}" if others else "")
        return None

    def bindings(self) -> dict[str, str]:
        """Uniform name -> quantity id, for variables bound to a system value of the interface."""
        return {
            v.name: SYSTEM_QUANTITIES[v.system]
            for v in self.variables
            if v.system is not None and v.system in SYSTEM_QUANTITIES
        }


@dataclass(frozen=True)
class Project:
    """A parsed ``.sprj`` file."""

    name: str
    passes: tuple[Pass, ...]

    def resolve(self, path: str) -> str | None:
        """The submission-relative name of a shader path, or None if it leaves the submission."""
        path = path.replace("\\", "/")
        if path.startswith("/") or re.match(r"[A-Za-z]:", path):
            return None
        joined = posixpath.normpath(posixpath.join(posixpath.dirname(self.name), path))
        if joined == ".." or joined.startswith("../"):
            return None
        return joined


    def locate(self, path: str, names: Collection[str]) -> str | None:
        """Which of ``names`` a shader path means; case and lost folders are forgiven when unique."""
        name = self.resolve(path)
        if name is None or name in names:
            return name
        for key in (str.lower, lambda n: posixpath.basename(n).lower()):
            matches = [n for n in names if key(n) == key(name)]
            if len(matches) == 1:
                return matches[0]
        return None


def parse_project(data: bytes, name: str) -> Project:
    """Parse a ``.sprj`` file; raise SubmissionError naming the file (and line) if it is not one."""
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise SubmissionError(
            f"{name} is not a SHADERed project: it declares a DOCTYPE or entities "
            "(SHADERed never writes them)",
            file=name,
        )
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        line = exc.position[0] if exc.position else None
        raise SubmissionError(
            f"{name} is not a valid SHADERed project (malformed XML: {exc.msg}); save it again from SHADERed",
            file=name,
            line=line,
        ) from None
    if root.tag != "project":
        raise SubmissionError(
            f"{name} is not a SHADERed project: the top element is <{root.tag}>, not <project>", file=name
        )
    pipeline = root.find("pipeline")
    passes = () if pipeline is None else tuple(_parse_pass(p) for p in pipeline.findall("pass"))
    return Project(name=name, passes=passes)


def _parse_pass(node: ET.Element) -> Pass:
    shaders = tuple(
        ShaderRef(
            stage=s.get("type", "").strip().lower(),
            path=s.get("path", "").strip().replace("\\", "/"),
            used=_flag(s.get("used"), default=True),
        )
        for s in node.findall("shader")
    )
    variables_node = node.find("variables")
    variables = () if variables_node is None else tuple(
        Variable(name=v.get("name", ""), type=v.get("type", ""), system=v.get("system"))
        for v in variables_node.findall("variable")
    )
    return Pass(
        name=node.get("name", "").strip() or "(unnamed pass)",
        kind=node.get("type", "shader").strip().lower(),
        active=_flag(node.get("active"), default=True),
        shaders=shaders,
        variables=variables,
    )


def _flag(value: str | None, default: bool) -> bool:
    if value is None:
        return default
    return value.strip().lower() not in {"false", "0", "no"}


def declared_uniforms(source: str) -> tuple[str, ...]:
    """Names of the uniforms a GLSL source declares (comma lists and block members included)."""
    return declared_uniform_names(source)
