"""Shared fixtures.

- ``assignment`` (session): the built-in exercise4 assignment, loaded and validated once.
- ``graders`` (session): one Grader per built-in assignment id on the default backend (EGL/llvmpipe),
  made on first use (``graders("exercise5")``) and shared by the session, with the corpus documents
  they graded (``tests/grader/corpora.py``); every GL context is created through ``grader.context``.
- ``grader`` (session): ``graders("exercise4")``, the suite's shared grader.
- ``grade`` (function): grades paths with the session grader and returns the result document (a dict).
- ``write_program`` (function): writes a vertex/fragment pair into a temporary folder.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from grader.assignment import Assignment, find_assignment, load_assignment
from grader.context import GLContext, create_context
from grader.grade import Grader

ROOT = Path(__file__).resolve().parent.parent
STARTER = ROOT / "reference_shaders" / "exercise4" / "starter.vert"


@pytest.fixture(scope="session")
def assignment() -> Assignment:
    return load_assignment(find_assignment("exercise4"))


class Graders:
    """One Grader per built-in assignment id, made on first use; ``documents`` caches graded corpus cases.

    They share one GL context, as a pool worker's graders do (one context, not one each: cheaper, and what
    the product runs; a grader makes its own context current before its GL work, see GLContext.use).
    """

    def __init__(self) -> None:
        self.made: dict[str, Grader] = {}
        self.documents: dict[Path, dict[str, Any]] = {}
        self.gl: GLContext | None = None

    def __call__(self, assignment_id: str) -> Grader:
        if assignment_id not in self.made:
            self.gl = self.gl or create_context()
            self.made[assignment_id] = Grader(load_assignment(find_assignment(assignment_id)), gl=self.gl)
        return self.made[assignment_id]

    def close(self) -> None:
        self.made.clear()
        if self.gl is not None:
            self.gl.release()  # the graders share it: released once
            self.gl = None


@pytest.fixture(scope="session")
def graders() -> Iterator[Graders]:
    made = Graders()
    yield made
    made.close()


@pytest.fixture(scope="session")
def grader(graders: Graders) -> Grader:
    return graders("exercise4")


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
