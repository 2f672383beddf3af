"""The live preview's GLSL 3.30 -> ES 3.00 translation (web/preview/glsl.js), by node's own test runner."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from ..conftest import ROOT

NODE = shutil.which("node")


@pytest.mark.skipif(NODE is None, reason="node is not installed (make setup installs npm and node)")
def test_the_translation_passes_its_node_tests() -> None:
    assert NODE is not None
    done = subprocess.run([NODE, "--test", str(ROOT / "tests" / "web" / "glsl.test.js")], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
