"""``shadergrade assignment validate``: previews for a good assignment, file and key for a broken one."""

from __future__ import annotations

import shutil
from pathlib import Path

from ..conftest import ROOT
from .conftest import run_cli


def test_the_builtin_assignment_is_valid_and_previewed(tmp_path: Path) -> None:
    proc = run_cli("assignment", "validate", "exercise4", "--out", tmp_path / "preview")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "valid: 5 tasks" in proc.stdout
    for program in ("phong", "blinn"):
        assert (tmp_path / "preview" / program / "ambient" / "01-reference.png").is_file()


def test_a_broken_manifest_is_reported_with_file_and_key(tmp_path: Path) -> None:
    folder = tmp_path / "exercise4"
    shutil.copytree(ROOT / "reference_shaders" / "exercise4", folder)
    manifest = folder / "assignment.toml"
    text = manifest.read_text(encoding="utf-8").replace('scenes = "../../scenes"', f'scenes = "{ROOT / "scenes"}"')
    manifest.write_text(text.replace("max_cluster = 4", 'max_cluster = "four"'), encoding="utf-8")
    proc = run_cli("assignment", "validate", folder, "--out", tmp_path / "preview")
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert f"problem: {manifest}: compare.max_cluster:" in proc.stdout


def test_a_vary_value_that_barely_changes_the_term_is_reported(tmp_path: Path) -> None:
    # Barely off the first diffuse check's own direction (1, 1, 1): its finite difference shows nothing.
    folder = tmp_path / "exercise4"
    shutil.copytree(ROOT / "reference_shaders" / "exercise4", folder)
    manifest = folder / "assignment.toml"
    text = manifest.read_text(encoding="utf-8").replace('scenes = "../../scenes"', f'scenes = "{ROOT / "scenes"}"')
    old = "vary = { light_dir = [[-0.35, -0.55, 0.76]] }"
    assert old in text
    manifest.write_text(text.replace(old, "vary = { light_dir = [[1.0, 1.0, 1.01]] }", 1), encoding="utf-8")
    proc = run_cli("assignment", "validate", folder, "--out", tmp_path / "preview")
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "tasks[1].checks[0] (diffuse: the handout's material, light at (1, 1, 1))" in proc.stdout
    assert "changes reference 'phong''s term in only" in proc.stdout
