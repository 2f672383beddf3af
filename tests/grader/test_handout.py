"""The manifest's ``handout`` key: a UTF-8 file in the assignment folder, read at load, part of the version."""

from __future__ import annotations

from pathlib import Path

import pytest

from grader.assignment import builtin_assignments_dir, load_assignment
from grader.errors import AssignmentError

from .test_manifest import _broken_copy

HANDOUT = 'handout = "handout.md"'


@pytest.mark.parametrize("assignment_id", ["exercise4", "exercise5"])
def test_the_built_in_assignments_publish_their_handouts(assignment_id: str) -> None:
    assignment = load_assignment(builtin_assignments_dir() / assignment_id)
    assert assignment.handout_name == "handout.md"
    assert assignment.handout_source == (builtin_assignments_dir() / assignment_id / "handout.md").read_text()


@pytest.mark.parametrize(("name", "content", "problem"), [
    ("missing.md", None, "file 'missing.md' not found"),
    ("../outside.md", b"# outside\n", "outside the assignment folder"),
    ("latin1.md", "# Übung\n".encode("latin-1"), "not UTF-8 text"),
    ("huge.md", b"x" * (256 * 1024 + 1), "a handout is at most 262144"),
])
def test_a_broken_handout_is_named_with_file_and_key(tmp_path: Path, name: str, content: bytes | None,
                                                     problem: str) -> None:
    folder = _broken_copy(tmp_path, HANDOUT, f'handout = "{name}"')
    if content is not None:
        (folder / name).write_bytes(content)
    with pytest.raises(AssignmentError) as info:
        load_assignment(folder)
    assert info.value.key == "handout" and info.value.path.endswith("assignment.toml")
    assert problem in str(info.value)


def test_editing_the_handout_makes_a_new_version(tmp_path: Path) -> None:
    folder = _broken_copy(tmp_path, HANDOUT, HANDOUT)
    (folder / "handout.md").write_text("# Lighting\n\nRead the *whole* text.\n")
    first = load_assignment(folder)
    (folder / "handout.md").write_text("# Lighting\n\nRead the *whole* text, twice.\n")
    second = load_assignment(folder)
    assert first.handout_source is not None and "twice" not in first.handout_source
    assert second.version != first.version
