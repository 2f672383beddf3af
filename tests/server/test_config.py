"""The service's settings: every variable validated at start, a bad one named in a usage error (exit 2)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from server.config import ConfigError, Settings, load_settings, variable

from ..conftest import ROOT


@pytest.mark.parametrize(("name", "value", "problem"), [
    ("SHADERGRADE_PROGRAM_TIMEOUT", "twenty", "valid number"),
    ("SHADERGRADE_PROGRAM_TIMEOUT", "0", "greater than 0"),
    ("SHADERGRADE_PORT", "eighty", "valid integer"),
    ("SHADERGRADE_MAX_UPLOAD_BYTES", "100", "greater than or equal to 1024"),
    ("SHADERGRADE_DEV", "maybe", "valid boolean"),
    ("SHADERGRADE_WORKERS", "-1", "greater than or equal to 0"),
    ("SHADERGRADE_QUEUE", "rabbitmq", "'local' or 'celery'"),
    ("SHADERGRADE_ASSIGNMENTS", "/no/such/folder", "not a directory"),
    ("SHADERGRADE_DATABASE_URL", "mysql://db/x", "only sqlite:// and postgresql://"),
])
def test_a_bad_value_is_a_config_error_naming_the_variable(name: str, value: str, problem: str) -> None:
    with pytest.raises(ConfigError) as raised:
        load_settings({name: value})
    assert str(raised.value).startswith(f"{name}=") and problem in str(raised.value)


def test_every_field_is_read_from_its_variable() -> None:
    names = {variable(field) for field in Settings.model_fields}
    assert {"SHADERGRADE_ASSIGNMENTS", "SHADERGRADE_PROGRAM_TIMEOUT", "SHADERGRADE_PUBLIC"} <= names
    assert all(name.startswith("SHADERGRADE_") for name in names)


def test_empty_variables_are_the_defaults(tmp_path: Path) -> None:
    empty = load_settings({variable(field): "" for field in Settings.model_fields})
    assert empty == load_settings({})
    assert (empty.port, empty.program_timeout, empty.workers, empty.queue) == (8000, 20.0, None, "local")
    assert empty.database_url == f"sqlite:///{Path('data').resolve() / 'shadergrade.db'}"
    chosen = load_settings({"SHADERGRADE_DATA_DIR": str(tmp_path), "SHADERGRADE_WORKERS": "0",
                            "SHADERGRADE_QUEUE": " Celery ", "SHADERGRADE_DEV": "yes"})
    assert (chosen.database_url, chosen.workers, chosen.queue, chosen.dev) == (
        f"sqlite:///{tmp_path / 'shadergrade.db'}", None, "celery", True)


def test_the_process_environment_reads_the_same_as_a_mapping(monkeypatch: pytest.MonkeyPatch,
                                                              tmp_path: Path) -> None:
    env = {"SHADERGRADE_DATA_DIR": str(tmp_path), "SHADERGRADE_PORT": "9001", "SHADERGRADE_ASSIGNMENTS": str(ROOT /
           "reference_shaders"), "SHADERGRADE_RATE_PER_TOKEN": "0", "SHADERGRADE_OPEN_PRACTICE": "1"}
    for name in [n for n in os.environ if n.startswith("SHADERGRADE_")]:
        monkeypatch.delenv(name)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    assert load_settings() == load_settings(env)
    monkeypatch.setenv("SHADERGRADE_LTI_TIMEOUT", "soon")
    with pytest.raises(ConfigError, match="^SHADERGRADE_LTI_TIMEOUT='soon'"):
        load_settings()


def test_serve_with_a_bad_timeout_stops_at_start_naming_it(tmp_path: Path) -> None:
    env = {**os.environ, "SHADERGRADE_DATA_DIR": str(tmp_path), "SHADERGRADE_PROGRAM_TIMEOUT": "20s"}
    proc = subprocess.run([sys.executable, "-m", "server.cli", "serve"], capture_output=True, text=True, cwd=ROOT,
                          env=env, timeout=60)
    assert proc.returncode == 2
    assert "SHADERGRADE_PROGRAM_TIMEOUT='20s'" in proc.stderr and "Traceback" not in proc.stderr
