"""The built wheel, installed into a fresh venv: it carries every bundled file, grades, batches and serves.

No network: the wheel is built with the installed setuptools (``--no-build-isolation``) and installed with
``--no-deps --no-index``.  The venv gets no copies of the dependencies either: folders of symbolic links
to this environment's installed distributions stand in for them, one holding exactly the wheel's core
requirements (and what those require), one adding the ``server`` extra's.  So the grading commands run
where FastAPI cannot be imported, and the service runs on what the extra declares, nothing more.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
import venv
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from email.parser import Parser
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement

from .conftest import ROOT

SOURCES = ("pyproject.toml", "README.md", "setup.py", "MANIFEST.in", "grader", "server", "reference_shaders",
           "scenes", "scripts/system-deps.sh")
BUNDLED_TREES = ("reference_shaders", "scenes")  # top level in the source tree, grader/_data/ in the wheel


@dataclass(frozen=True)
class Installed:
    wheel: Path
    venv: Path
    core: dict[str, str]  # the environment of a core install (no extra)
    server: dict[str, str]  # ... with the server extra's dependencies too
    work: Path

    def run(self, env: dict[str, str], *args: str | Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
        return subprocess.run([str(a) for a in args], capture_output=True, text=True, cwd=self.work, env=env,
                              timeout=timeout)

    @property
    def python(self) -> Path:
        return self.venv / "bin" / "python"

    @property
    def script(self) -> Path:
        return self.venv / "bin" / "shadergrade"


def _ignore(_: str, names: list[str]) -> set[str]:
    return {n for n in names if n == "__pycache__" or n.endswith(".egg-info") or n == "build"}


def _requirements(declared: list[str], extras: set[str]) -> set[str]:
    """The names of the distributions ``declared`` needs with ``extras``, and everything they need (installed)."""
    needed: set[str] = set()
    todo = [(Requirement(r), extras) for r in declared]
    while todo:
        requirement, wanted = todo.pop()
        if requirement.marker is not None and not any(requirement.marker.evaluate({"extra": e})
                                                      for e in (wanted or {""})):
            continue
        name = metadata.distribution(requirement.name).metadata["Name"]
        if name.lower() in needed:
            continue
        needed.add(name.lower())
        todo.extend((Requirement(r), set(requirement.extras)) for r in metadata.requires(name) or [])
    return needed


def _site(folder: Path, names: set[str]) -> Path:
    """A folder of links to the installed files of the distributions ``names`` (a site-packages of them only)."""
    folder.mkdir()
    for name in names:
        dist = metadata.distribution(name)
        for top in {Path(str(f)).parts[0] for f in dist.files or [] if not str(f).startswith("..")}:
            source = Path(str(dist.locate_file(top)))
            if top != "__pycache__" and source.exists() and not (folder / top).exists():
                (folder / top).symlink_to(source)
    return folder


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    base = tmp_path_factory.mktemp("wheel")
    project = base / "project"
    for name in SOURCES:
        source, dest = ROOT / name, project / name
        dest.parent.mkdir(parents=True, exist_ok=True)
        if source.is_dir():
            shutil.copytree(source, dest, ignore=_ignore)
        else:
            shutil.copy2(source, dest)
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                            "--no-index", "-w", str(base / "dist"), str(project)], capture_output=True, text=True,
                           timeout=300)
    assert built.returncode == 0, built.stderr
    (wheel,) = (base / "dist").glob("shadergrade-*.whl")
    env_dir = base / "venv"
    venv.create(env_dir, with_pip=False)  # pip runs from here (--python): no copy of it, no network
    done = subprocess.run([sys.executable, "-m", "pip", "--python", str(env_dir / "bin" / "python"), "install",
                           "-q", "--no-deps", "--no-index", str(wheel)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    with zipfile.ZipFile(wheel) as archive:
        info = next(n for n in archive.namelist() if n.endswith(".dist-info/METADATA"))
        fields = Parser().parsestr(archive.read(info).decode())
    declared = fields.get_all("Requires-Dist") or []
    core = _site(base / "core-site", _requirements(declared, set()))
    server = _site(base / "server-site", _requirements(declared, {"server"}))
    (site_packages,) = (env_dir / "lib").glob("python3*/site-packages")
    (site_packages / "shadergrade-test-deps.pth").write_text(f"{core}\n")
    clean = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    work = base / "work"
    work.mkdir()
    return Installed(wheel=wheel, venv=env_dir, core=clean, server={**clean, "PYTHONPATH": str(server)},
                     work=work)


def test_the_wheel_carries_every_bundled_file(installed: Installed) -> None:
    with zipfile.ZipFile(installed.wheel) as archive:
        names = set(archive.namelist())
    expected = {p.relative_to(ROOT).as_posix() for package in ("grader", "server")
                for p in (ROOT / package).rglob("*") if p.is_file() and "__pycache__" not in p.parts}
    expected |= {f"grader/_data/{p.relative_to(ROOT).as_posix()}" for tree in BUNDLED_TREES
                 for p in (ROOT / tree).rglob("*") if p.is_file()}
    assert expected - names == set()
    assert {"server/migrations/script.py.mako", "server/web/templates/base.html", "grader/_data/pyproject.toml",
            "grader/_data/scenes/sphere.toml"} <= names


def test_the_installed_copy_grades_without_the_server_extra(installed: Installed) -> None:
    where = installed.run(installed.core, installed.python, "-c", "import grader; print(grader.__file__)")
    assert where.returncode == 0, where.stderr
    assert Path(where.stdout.strip()).is_relative_to(installed.venv)  # the wheel's copy, not the checkout
    no_fastapi = installed.run(installed.core, installed.python, "-c", "import fastapi")
    assert "No module named 'fastapi'" in no_fastapi.stderr
    graded = installed.run(installed.core, installed.script, "grade", "--json", ROOT / "examples" / "submission")
    assert graded.returncode == 0, graded.stderr
    result = json.loads(graded.stdout)
    assert result["status"] == "graded" and result["tasks"] and all(task["passed"] for task in result["tasks"])


def test_the_installed_copy_runs_a_batch_without_the_server_extra(installed: Installed) -> None:
    shutil.copytree(ROOT / "examples" / "submission", installed.work / "class" / "s0000001")
    done = installed.run(installed.core, installed.script, "batch", installed.work / "class", "--out",
                         installed.work / "grades", "--jobs", "1")
    assert done.returncode == 0, done.stderr
    assert (installed.work / "grades" / "report" / "index.html").is_file()
    (row,) = [line for line in (installed.work / "grades" / "grades.csv").read_text().splitlines()
              if line.startswith("s0000001,")]
    assert row.endswith(",graded"), row


def test_a_service_command_without_the_extra_names_it(installed: Installed) -> None:
    done = installed.run(installed.core, installed.script, "serve")
    assert done.returncode == 2
    assert "pip install 'shadergrade[server]'" in done.stderr and "Traceback" not in done.stderr


@pytest.fixture()
def serving(installed: Installed) -> Iterator[int]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # The Celery queue: the service starts no GL worker of its own (grade and batch above prove the pool), and
    # the extra's Celery and Redis client are loaded; no task is sent, so Redis need not answer.
    env = {**installed.server, "SHADERGRADE_DATA_DIR": str(installed.work / "data"), "SHADERGRADE_DEV": "1",
           "SHADERGRADE_QUEUE": "celery"}
    with subprocess.Popen([installed.script, "serve", "--port", str(port)], cwd=installed.work, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) as proc:
        try:
            yield port
        finally:
            proc.terminate()
            proc.wait(timeout=30)


def _get(url: str) -> bytes:
    with urllib.request.urlopen(url, timeout=5) as response:
        body: bytes = response.read()
        return body


def test_the_installed_copy_serves_on_the_server_extra(installed: Installed, serving: int) -> None:
    base = f"http://127.0.0.1:{serving}"
    deadline = time.monotonic() + 60
    while True:
        try:
            health = json.loads(_get(f"{base}/healthz"))
            break
        except OSError:
            if time.monotonic() > deadline:
                raise RuntimeError("the installed service did not answer /healthz within 60 s") from None
            time.sleep(0.2)
    assert health["status"] == "ok" and health["grading"] is True
    assert b"</html>" in _get(f"{base}/instructor/login")  # a page template, from the wheel's package data
    assert _get(f"{base}/static/shadergrade.css")  # and a static file
