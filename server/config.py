"""Service configuration from ``SHADERGRADE_*`` environment variables, validated at start."""

from __future__ import annotations

import os
import re
import secrets
from dataclasses import dataclass, field, replace
from pathlib import Path
from urllib.parse import urlsplit

from grader.assignment import builtin_assignments_dir
from grader.errors import GraderError

QUEUES = ("local", "celery")
DEFAULT_BROKER_URL = "redis://127.0.0.1:6379/0"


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
    secret_key: str | None = field(default=None, repr=False)  # signs student sessions; see `with_secret_key`
    open_practice: bool = False
    retention_days: int = 0  # 0 keeps submissions forever
    webhook_secret: str | None = field(default=None, repr=False)  # signs webhook bodies (server/webhooks.py)
    webhook_attempts: int = 6
    webhook_backoff: float = 1.0  # seconds before the second attempt, doubled before each further one
    webhook_timeout: float = 10.0  # seconds per attempt
    rate_per_token: int = 60  # new submissions a minute; 0 is no limit
    rate_per_student: int = 10
    # Open practice (anyone may open a session): new sessions and submissions a minute per client address.
    practice_sessions_per_address: int = 30  # a class behind one NAT still gets in
    practice_rate_per_address: int = 20
    queue: str = "local"  # "local": an in-process grading pool; "celery": workers (`shadergrade worker`)
    broker_url: str = field(default=DEFAULT_BROKER_URL, repr=False)  # may carry a password
    celery_queue: str = "shadergrade"  # the broker queue's name (one per service sharing a Redis)
    public_url: str | None = None  # scheme://host[:port] browsers use (SHADERGRADE_PUBLIC_URL), validated
    # Every folder in it is an assignment the service grades (SHADERGRADE_ASSIGNMENTS; server/course.py).
    assignments_dir: Path = field(default_factory=builtin_assignments_dir)
    lti_attempts: int = 10  # grade posts to an LMS (server/lti/ags.py) before giving up
    lti_backoff: float = 5.0  # seconds before the second post, doubled before each further one
    lti_timeout: float = 10.0  # seconds per call to an LMS

    @property
    def origin(self) -> str:
        """The service's public origin: links, cookies and the same-origin check use it, never the Host header."""
        if self.public_url is not None:
            return self.public_url
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}"

    @property
    def https(self) -> bool:
        """Whether browsers reach the service over TLS (cookies are then Secure and HSTS is sent)."""
        return self.origin.startswith("https://")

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


def _float(env: dict[str, str], name: str, default: float) -> float:
    raw = env.get(name)
    if raw is None or raw == "":
        return default
    try:
        value = float(raw)
    except ValueError:
        raise ConfigError(f"{name}={raw!r} is not a number") from None
    if not value > 0:
        raise ConfigError(f"{name}={value} must be positive")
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


def _queue(env: dict[str, str]) -> tuple[str, str, str]:
    """SHADERGRADE_QUEUE, SHADERGRADE_BROKER_URL and SHADERGRADE_CELERY_QUEUE, validated."""
    queue = (env.get("SHADERGRADE_QUEUE") or "local").strip().lower()
    if queue not in QUEUES:
        raise ConfigError(f"SHADERGRADE_QUEUE={queue!r} is not one of {', '.join(QUEUES)}")
    broker = env.get("SHADERGRADE_BROKER_URL") or DEFAULT_BROKER_URL
    if not broker.startswith(("redis://", "rediss://")):  # the workers' leases live in Redis too (server/queue.py)
        scheme = broker.partition(":")[0]
        raise ConfigError(f"SHADERGRADE_BROKER_URL has the scheme {scheme!r}: only redis:// and rediss:// "
                          "(Redis) are supported")
    name = env.get("SHADERGRADE_CELERY_QUEUE") or "shadergrade"
    if not re.fullmatch(r"[A-Za-z0-9_.:-]{1,100}", name):
        raise ConfigError(f"SHADERGRADE_CELERY_QUEUE={name!r} must be 1-100 letters, digits or _.:-")
    return queue, broker, name


def _public_url(env: dict[str, str]) -> str | None:
    """SHADERGRADE_PUBLIC_URL as ``scheme://host[:port]`` (lower case, no trailing slash), validated."""
    raw = (env.get("SHADERGRADE_PUBLIC_URL") or "").strip()
    if not raw:
        return None
    problem = f"SHADERGRADE_PUBLIC_URL={raw!r} must be scheme://host[:port] (http or https, no path)"
    try:
        url = urlsplit(raw)
        port = url.port
    except ValueError:
        raise ConfigError(problem) from None
    if url.scheme not in ("http", "https") or not url.hostname or url.username is not None \
            or url.password is not None or url.path not in ("", "/") or url.query or url.fragment \
            or not re.fullmatch(r"[A-Za-z0-9.:\[\]-]+", url.netloc):
        raise ConfigError(problem)
    host = f"[{url.hostname}]" if ":" in url.hostname else url.hostname.lower()
    default = {"http": 80, "https": 443}[url.scheme]
    return f"{url.scheme}://{host}" + (f":{port}" if port is not None and port != default else "")


def load_settings(env: dict[str, str] | None = None) -> Settings:
    """Read and validate the settings; raise ConfigError with the variable's name."""
    env = dict(os.environ) if env is None else env
    dev = _flag(env, "SHADERGRADE_DEV", False)
    data_dir = Path(env.get("SHADERGRADE_DATA_DIR") or "data").resolve()
    url = env.get("SHADERGRADE_DATABASE_URL") or f"sqlite:///{data_dir / 'shadergrade.db'}"
    if not url.startswith(("sqlite:", "postgresql")):
        raise ConfigError(f"SHADERGRADE_DATABASE_URL={url!r}: only sqlite:// and postgresql:// are supported")
    host = env.get("SHADERGRADE_HOST") or "127.0.0.1"
    public_url = _public_url(env)
    allow_private = _flag(env, "SHADERGRADE_ALLOW_PRIVATE_CALLBACKS", False)
    # Outside development mode the unsafe conveniences must be asked for by name.
    if not dev and host not in ("127.0.0.1", "localhost", "::1") and not _flag(env, "SHADERGRADE_PUBLIC", False):
        raise ConfigError(f"SHADERGRADE_HOST={host!r} listens beyond this machine: set SHADERGRADE_PUBLIC=1 "
                              "behind a TLS proxy, or SHADERGRADE_DEV=1 for development")
    if not dev and host not in ("127.0.0.1", "localhost", "::1") and public_url is None:
        raise ConfigError(f"SHADERGRADE_HOST={host!r} listens beyond this machine: set SHADERGRADE_PUBLIC_URL to "
                          "the address browsers use (for example https://grading.example.edu)")
    workers = _int(env, "SHADERGRADE_WORKERS", 0, minimum=0) or None
    assignments_dir = Path(env.get("SHADERGRADE_ASSIGNMENTS") or builtin_assignments_dir()).resolve()
    if not assignments_dir.is_dir():
        raise ConfigError(f"SHADERGRADE_ASSIGNMENTS={str(assignments_dir)!r} is not a directory")
    queue, broker, celery_queue = _queue(env)
    timeout = float(env.get("SHADERGRADE_PROGRAM_TIMEOUT") or 20.0)
    if timeout <= 0:
        raise ConfigError("SHADERGRADE_PROGRAM_TIMEOUT must be positive")
    return Settings(
        data_dir=data_dir, database_url=url, host=host, port=_int(env, "SHADERGRADE_PORT", 8000, minimum=1),
        dev=dev, workers=workers, program_timeout=timeout,
        max_upload_bytes=_int(env, "SHADERGRADE_MAX_UPLOAD_BYTES", 16 * 1024 * 1024, minimum=1024),
        allow_private_callbacks=allow_private, secret_key=_secret(env),
        open_practice=_flag(env, "SHADERGRADE_OPEN_PRACTICE", False),
        retention_days=_int(env, "SHADERGRADE_RETENTION_DAYS", 0, minimum=0),
        webhook_secret=env.get("SHADERGRADE_WEBHOOK_SECRET") or None,
        webhook_attempts=_int(env, "SHADERGRADE_WEBHOOK_ATTEMPTS", 6, minimum=1),
        webhook_backoff=_float(env, "SHADERGRADE_WEBHOOK_BACKOFF", 1.0),
        webhook_timeout=_float(env, "SHADERGRADE_WEBHOOK_TIMEOUT", 10.0),
        rate_per_token=_int(env, "SHADERGRADE_RATE_PER_TOKEN", 60, minimum=0),
        rate_per_student=_int(env, "SHADERGRADE_RATE_PER_STUDENT", 10, minimum=0),
        practice_sessions_per_address=_int(env, "SHADERGRADE_PRACTICE_SESSIONS_PER_ADDRESS", 30, minimum=0),
        practice_rate_per_address=_int(env, "SHADERGRADE_PRACTICE_RATE_PER_ADDRESS", 20, minimum=0),
        queue=queue, broker_url=broker, celery_queue=celery_queue, public_url=public_url,
        assignments_dir=assignments_dir,
        lti_attempts=_int(env, "SHADERGRADE_LTI_ATTEMPTS", 10, minimum=1),
        lti_backoff=_float(env, "SHADERGRADE_LTI_BACKOFF", 5.0),
        lti_timeout=_float(env, "SHADERGRADE_LTI_TIMEOUT", 10.0),
    )


MIN_SECRET_KEY = 32
SECRET_KEY_HELP = ("set SHADERGRADE_SECRET_KEY to a long random string (for example the output of "
                   "`python -c 'import secrets; print(secrets.token_urlsafe(32))'`), or SHADERGRADE_DEV=1 "
                   "to keep a generated one in the data directory")


def _secret(env: dict[str, str]) -> str | None:
    raw = env.get("SHADERGRADE_SECRET_KEY") or None
    if raw is not None and len(raw) < MIN_SECRET_KEY:
        raise ConfigError(f"SHADERGRADE_SECRET_KEY is {len(raw)} characters; it needs at least {MIN_SECRET_KEY}: "
                          + SECRET_KEY_HELP)
    return raw


def with_secret_key(settings: Settings, required: bool = True) -> Settings:
    """The settings with the session-signing key: the configured one, or in development mode one generated
    into the data directory; outside development mode a missing key is a ConfigError when ``required``."""
    if settings.secret_key is not None:
        return settings
    if not settings.dev:
        if required:
            raise ConfigError("SHADERGRADE_SECRET_KEY is not set: student links and sessions need it; "
                              + SECRET_KEY_HELP)
        return settings
    return replace(settings, secret_key=generated_secret(settings.data_dir / "secret_key"))


def generated_secret(path: Path) -> str:
    """The random secret kept in ``path``, created there (readable by the service only) on first use."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        pass
    else:
        with os.fdopen(fd, "w") as out:
            out.write(secrets.token_urlsafe(32))
    return path.read_text().strip()
