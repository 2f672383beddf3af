"""The Docker image copies every package the console script imports (this machine cannot build it)."""

from __future__ import annotations

import re
import tomllib

from .conftest import ROOT


def test_the_image_copies_every_package_and_data_folder_the_project_needs() -> None:
    dockerfile = (ROOT / "docker" / "Dockerfile").read_text()
    copied = {m.group(1) for m in re.finditer(r"^COPY (\S+) ", dockerfile, re.M)}
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    entry = project["project"]["scripts"]["shadergrade"].split(":")[0].split(".")[0]
    packages = {entry, "grader"}
    assert packages <= copied, f"the image lacks {packages - copied}"
    assert {"reference_shaders", "scenes"} <= copied  # the built-in assignment and its scenes
