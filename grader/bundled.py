"""The files the package carries: the built-in assignments, the scenes, the project files Gradescope installs.

An installed wheel has them as package data under ``grader/_data/`` (``setup.py`` copies them there at
build time); a checkout, editable or on PYTHONPATH, has them as the top-level folders beside ``grader/``,
where the design keeps them.  Both are found from the package's own location by importlib.resources.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from grader.errors import GraderError

DATA = "_data"  # the folder inside the package (setup.py writes it)


def package_dir() -> Path:
    """The ``grader`` package as a folder: assignments are read as files, so it must be on the file system."""
    root = files("grader")
    if not isinstance(root, Path):  # a zip import, for example; nothing here supports that
        raise GraderError(f"the grader package at {root} is not a folder on the file system; install it with pip")
    return root


def bundled(name: str) -> Path:
    """The bundled file or folder ``name`` (``reference_shaders``, ``scenes``, ``pyproject.toml``, ...)."""
    packaged = package_dir() / DATA / name
    if packaged.exists():
        return packaged
    checkout = package_dir().parent / name
    if checkout.exists():
        return checkout
    raise GraderError(f"the bundled {name!r} is neither in {packaged.parent} (a wheel) nor in "
                      f"{checkout.parent} (a checkout): a broken installation")
