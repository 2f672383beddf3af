"""The assignment version covers every file the manifest uses, wherever it lies in the folder."""

from __future__ import annotations

import shutil
from pathlib import Path

from grader.assignment import builtin_assignments_dir, load_assignment

from ..conftest import ROOT


def _copy_with_reference_in_subfolder(target: Path) -> Path:
    """Exercise 4, self-contained (its own scenes), with the reference fragment shader under ``refs/``."""
    folder = target / "exercise4"
    shutil.copytree(builtin_assignments_dir() / "exercise4", folder)
    shutil.copytree(ROOT / "scenes", folder / "scenes")
    (folder / "refs").mkdir()
    (folder / "reference.frag").rename(folder / "refs" / "reference.frag")
    manifest = folder / "assignment.toml"
    text = manifest.read_text()
    assert text.count('fragment = "reference.frag"') == 4 and 'scenes = "../../scenes"' in text
    manifest.write_text(text.replace('fragment = "reference.frag"', 'fragment = "refs/reference.frag"')
                        .replace('scenes = "../../scenes"', 'scenes = "scenes"'))
    return folder


def test_editing_a_reference_in_a_subfolder_changes_the_version(tmp_path: Path) -> None:
    folder = _copy_with_reference_in_subfolder(tmp_path)
    before = load_assignment(folder).version
    reference = folder / "refs" / "reference.frag"
    reference.write_text(reference.read_text() + "\n// an edit that changes no pixel\n")
    assert load_assignment(folder).version != before


def test_every_used_file_changes_the_version_and_an_unused_one_does_not(tmp_path: Path) -> None:
    folder = _copy_with_reference_in_subfolder(tmp_path)
    versions = {load_assignment(folder).version}
    (folder / "notes.txt").write_text("the author's notes, used by nothing")
    assert load_assignment(folder).version in versions
    for used in ("mistakes.vert", "starter.vert", "starter.frag", "scenes/sphere.toml"):
        path = folder / used
        path.write_text(path.read_text() + "\n# edited\n" if used.endswith(".toml") else
                        path.read_text() + "\n// edited\n")
        version = load_assignment(folder).version
        assert version not in versions, used
        versions.add(version)
