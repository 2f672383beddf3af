"""Shared fixtures.

- ``assignment`` (session): the built-in exercise4 assignment, loaded and validated once.
- ``grader`` (session): a Grader on the default backend (EGL/llvmpipe); its GL context is the suite's
  shared context, created through ``grader.context`` like every other context.
- ``grade`` (function): grades paths with the session grader and returns the result document (a dict).
- ``write_program`` (function): writes a vertex/fragment pair into a temporary folder.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from grader.assignment import Assignment, find_assignment, load_assignment
from grader.grade import Grader

ROOT = Path(__file__).resolve().parent.parent
STARTER = ROOT / "reference_shaders" / "exercise4" / "starter.vert"


@pytest.fixture(scope="session")
def assignment() -> Assignment:
    return load_assignment(find_assignment("exercise4"))


@pytest.fixture(scope="session")
def grader(assignment: Assignment) -> Iterator[Grader]:
    g = Grader(assignment)
    yield g
    g.close()


@pytest.fixture()
def grade(grader: Grader) -> Callable[..., dict[str, Any]]:
    def run(*paths: Path) -> dict[str, Any]:
        return grader.grade_paths(list(paths)).to_json()

    return run


@pytest.fixture()
def write_program(tmp_path: Path) -> Callable[..., Path]:
    def write(fragment: str, vertex: str | None = None, name: str = "phong") -> Path:
        folder = tmp_path / name
        folder.mkdir(exist_ok=True)
        (folder / f"{name}.frag").write_text(fragment, encoding="utf-8")
        (folder / f"{name}.vert").write_text(vertex or STARTER.read_text(), encoding="utf-8")
        return folder

    return write
