"""Service configuration from ``SHADERGRADE_*`` environment variables, validated at start."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from grader.errors import GraderError


class ConfigError(GraderError):
    """A setting is missing or invalid; the message names the variable (a usage error, exit 2)."""


@dataclass(frozen=True)
class Settings:
    """Everything the service reads from its environment."""

    data_dir: Path
    database_url: str
    host: str
    port: int
    dev: bool
    workers: int | None
    program_timeout: float
    max_upload_bytes: int
    allow_private_callbacks: bool

    @property
    def artifacts(self) -> Path:
        """Where feedback images and other files are stored."""
        return self.data_dir / "artifacts"


def _int(env: dict[str, str], name: str, default: int, minimum: int = 0) -> int:
    raw = env.get(name)
    if raw is None or raw == "":
        return default
    try:
        value = int(raw)
    except ValueError:
        raise ConfigError(f"{name}={raw!r} is not an integer") from None
    if value < minimum:
        raise ConfigError(f"{name}={value} must be at least {minimum}")
    return value


def _flag(env: dict[str, str], name: str, default: bool) -> bool:
    raw = env.get(name, "").strip().lower()
    if raw == "":
        return default
    if raw in ("1", "true", "yes", "on"):
        return True
    if raw in ("0", "false", "no", "off"):
        return False
    raise ConfigError(f"{name}={raw!r} is not a boolean (use 1 or 0)")


def load_settings(env: dict[str, str] | None = None) -> Settings:
    """Read and validate the settings; raise ConfigError with the variable's name."""
    env = dict(os.environ) if env is None else env
    dev = _flag(env, "SHADERGRADE_DEV", False)
    data_dir = Path(env.get("SHADERGRADE_DATA_DIR") or "data").resolve()
    url = env.get("SHADERGRADE_DATABASE_URL") or f"sqlite:///{data_dir / 'shadergrade.db'}"
    if not url.startswith(("sqlite:", "postgresql")):
        raise ConfigError(f"SHADERGRADE_DATABASE_URL={url!r}: only sqlite:// and postgresql:// are supported")
    host = env.get("SHADERGRADE_HOST") or "127.0.0.1"
    allow_private = _flag(env, "SHADERGRADE_ALLOW_PRIVATE_CALLBACKS", False)
    # Outside development mode the unsafe conveniences must be asked for by name.
    if not dev and host not in ("127.0.0.1", "localhost", "::1") and not _flag(env, "SHADERGRADE_PUBLIC", False):
        raise ConfigError(f"SHADERGRADE_HOST={host!r} listens beyond this machine: set SHADERGRADE_PUBLIC=1 "
                              "behind a TLS proxy, or SHADERGRADE_DEV=1 for development")
    workers = _int(env, "SHADERGRADE_WORKERS", 0, minimum=0) or None
    timeout = float(env.get("SHADERGRADE_PROGRAM_TIMEOUT") or 20.0)
    if timeout <= 0:
        raise ConfigError("SHADERGRADE_PROGRAM_TIMEOUT must be positive")
    return Settings(
        data_dir=data_dir, database_url=url, host=host, port=_int(env, "SHADERGRADE_PORT", 8000, minimum=1),
        dev=dev, workers=workers, program_timeout=timeout,
        max_upload_bytes=_int(env, "SHADERGRADE_MAX_UPLOAD_BYTES", 16 * 1024 * 1024, minimum=1024),
        allow_private_callbacks=allow_private,
    )
