"""The one build step pyproject.toml cannot say: a wheel carries the bundled data inside the package.

The source tree keeps ``reference_shaders/`` and ``scenes/`` at its top level (the design card), and a
wheel has no top level, so the build copies them, with the project files the Gradescope zip packs, into
``grader/_data/``.  ``grader.bundled`` finds them there with importlib.resources, or in a checkout (editable
or on PYTHONPATH) at the top level, where they are.  Everything else is declared in pyproject.toml.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
# Copied into grader/_data/ under the same relative names, so a manifest's `scenes = "../../scenes"` holds.
BUNDLED = ("reference_shaders", "scenes", "pyproject.toml", "README.md", "scripts/system-deps.sh")


class BuildWithData(build_py):
    """build_py, then the bundled data into the built package."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads the checkout's own folders
        target = Path(self.build_lib) / "grader" / "_data"
        for name in BUNDLED:
            source, dest = ROOT / name, target / name
            if source.is_dir():
                shutil.copytree(source, dest, dirs_exist_ok=True, ignore=shutil.ignore_patterns("__pycache__"))
            else:
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(source, dest)


setup(cmdclass={"build_py": BuildWithData})
