"""Service configuration: one pydantic-settings class read from ``SHADERGRADE_*`` variables, validated at start.

Every field is the variable ``SHADERGRADE_<FIELD>`` (except ``assignments_dir``: ``SHADERGRADE_ASSIGNMENTS``);
an empty variable is the default.  A bad value is a ConfigError naming the variable, before anything starts.
"""

from __future__ import annotations

import os
import re
import secrets
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal
from urllib.parse import urlsplit

from pydantic import Field, ValidationError, ValidationInfo, field_validator, model_validator
from pydantic_settings import BaseSettings, PydanticBaseSettingsSource, SettingsConfigDict

from grader import GraderError, builtin_assignments_dir

PREFIX = "SHADERGRADE_"
QUEUES = ("local", "celery")
DEFAULT_BROKER_URL = "redis://127.0.0.1:6379/0"
LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")
MIN_SECRET_KEY = 32
SECRET_KEY_HELP = ("set SHADERGRADE_SECRET_KEY to a long random string (for example the output of "
                   "`python -c 'import secrets; print(secrets.token_urlsafe(32))'`), or SHADERGRADE_DEV=1 "
                   "to keep a generated one in the data directory")


class ConfigError(GraderError):
    """A setting is missing or invalid; the message names the variable (a usage error, exit 2)."""


class Settings(BaseSettings):
    """Everything the service reads from its environment (``SHADERGRADE_<FIELD>``)."""

    model_config = SettingsConfigDict(env_prefix=PREFIX, env_ignore_empty=True, frozen=True, extra="ignore",
                                      validate_default=True, populate_by_name=True)

    dev: bool = False  # development mode: a generated secret key, a demo student, any listening address
    data_dir: Path = Path("data")  # the SQLite database, feedback images, the generated secret key
    database_url: str = ""  # sqlite:// or postgresql://; empty is SQLite in the data directory
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=1)
    public: bool = False  # asked for by name: listen beyond this machine (behind a TLS proxy)
    public_url: str | None = None  # scheme://host[:port] browsers use, normalised
    allow_private_callbacks: bool = False
    workers: int | None = Field(default=None, ge=0)  # grading processes; 0 or empty is one per CPU (None)
    program_timeout: float = Field(default=20.0, gt=0)  # CPU seconds for all of a submission's programs
    max_upload_bytes: int = Field(default=16 * 1024 * 1024, ge=1024)
    secret_key: str | None = Field(default=None, repr=False)  # signs student sessions; see `with_secret_key`
    open_practice: bool = False
    retention_days: int = Field(default=0, ge=0)  # 0 keeps submissions forever
    webhook_secret: str | None = Field(default=None, repr=False)  # signs webhook bodies (server/webhooks.py)
    webhook_attempts: int = Field(default=6, ge=1)
    webhook_backoff: float = Field(default=1.0, gt=0)  # seconds before the second attempt, doubled before each next
    webhook_timeout: float = Field(default=10.0, gt=0)  # seconds per attempt
    rate_per_token: int = Field(default=60, ge=0)  # new submissions a minute; 0 is no limit
    rate_per_student: int = Field(default=10, ge=0)
    # Open practice (anyone may open a session): new sessions and submissions a minute per client address.
    practice_sessions_per_address: int = Field(default=30, ge=0)  # a class behind one NAT still gets in
    practice_rate_per_address: int = Field(default=20, ge=0)
    queue: Literal["local", "celery"] = "local"  # "local": an in-process grading pool; "celery": `shadergrade worker`
    broker_url: str = Field(default=DEFAULT_BROKER_URL, repr=False)  # may carry a password
    # The broker queue's name: one per service sharing a Redis.
    celery_queue: str = Field(default="shadergrade", pattern=r"^[A-Za-z0-9_.:-]{1,100}$")
    # Every folder in it is an assignment the service grades (server/course.py).
    assignments_dir: Path = Field(default_factory=builtin_assignments_dir, validation_alias="SHADERGRADE_ASSIGNMENTS")
    lti_attempts: int = Field(default=10, ge=1)  # grade posts to an LMS (server/lti/ags.py) before giving up
    lti_backoff: float = Field(default=5.0, gt=0)  # seconds before the second post, doubled before each next
    lti_timeout: float = Field(default=10.0, gt=0)  # seconds per call to an LMS

    @field_validator("data_dir", "assignments_dir")
    @classmethod
    def _absolute(cls, value: Path) -> Path:
        return value.resolve()

    @field_validator("assignments_dir")
    @classmethod
    def _a_folder(cls, value: Path) -> Path:
        if not value.is_dir():
            raise ValueError(f"{PREFIX}ASSIGNMENTS={str(value)!r} is not a directory")
        return value

    @field_validator("database_url")
    @classmethod
    def _database(cls, value: str, info: ValidationInfo) -> str:
        if not value:
            return f"sqlite:///{info.data.get('data_dir', Path('data').resolve()) / 'shadergrade.db'}"
        if not value.startswith(("sqlite:", "postgresql")):
            raise ValueError(f"{PREFIX}DATABASE_URL={value!r}: only sqlite:// and postgresql:// are supported")
        return value

    @field_validator("workers")
    @classmethod
    def _workers(cls, value: int | None) -> int | None:
        return value or None

    @field_validator("queue", mode="before")
    @classmethod
    def _queue(cls, value: Any) -> Any:
        return value.strip().lower() if isinstance(value, str) else value

    @field_validator("broker_url")
    @classmethod
    def _broker(cls, value: str) -> str:
        if not value.startswith(("redis://", "rediss://")):  # the workers' leases live in Redis too (server/queue.py)
            raise ValueError(f"{PREFIX}BROKER_URL has the scheme {value.partition(':')[0]!r}: only redis:// and "
                             "rediss:// (Redis) are supported")
        return value

    @field_validator("public_url", mode="before")
    @classmethod
    def _public_url(cls, value: Any) -> Any:
        return _public_url(value) if isinstance(value, str) else value

    @field_validator("secret_key")
    @classmethod
    def _secret(cls, value: str | None) -> str | None:
        if value is not None and len(value) < MIN_SECRET_KEY:
            raise ValueError(f"{PREFIX}SECRET_KEY is {len(value)} characters; it needs at least {MIN_SECRET_KEY}: "
                             + SECRET_KEY_HELP)
        return value

    @model_validator(mode="after")
    def _listening(self) -> Settings:
        # Outside development mode the unsafe conveniences must be asked for by name.
        if not self.dev and self.host not in LOCAL_HOSTS and not self.public:
            raise ValueError(f"{PREFIX}HOST={self.host!r} listens beyond this machine: set {PREFIX}PUBLIC=1 "
                             f"behind a TLS proxy, or {PREFIX}DEV=1 for development")
        if not self.dev and self.host not in LOCAL_HOSTS and self.public_url is None:
            raise ValueError(f"{PREFIX}HOST={self.host!r} listens beyond this machine: set {PREFIX}PUBLIC_URL to "
                             "the address browsers use (for example https://grading.example.edu)")
        return self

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


def variable(field: str) -> str:
    """The environment variable of a settings field."""
    alias = Settings.model_fields[field].validation_alias
    return alias if isinstance(alias, str) else PREFIX + field.upper()


def _public_url(raw: str) -> str | None:
    """SHADERGRADE_PUBLIC_URL as ``scheme://host[:port]`` (lower case, no trailing slash), validated."""
    raw = raw.strip()
    if not raw:
        return None
    problem = f"{PREFIX}PUBLIC_URL={raw!r} must be scheme://host[:port] (http or https, no path)"
    try:
        url = urlsplit(raw)
        port = url.port
    except ValueError:
        raise ValueError(problem) from None
    if url.scheme not in ("http", "https") or not url.hostname or url.username is not None \
            or url.password is not None or url.path not in ("", "/") or url.query or url.fragment \
            or not re.fullmatch(r"[A-Za-z0-9.:\[\]-]+", url.netloc):
        raise ValueError(problem)
    host = f"[{url.hostname}]" if ":" in url.hostname else url.hostname.lower()
    default = {"http": 80, "https": 443}[url.scheme]
    return f"{url.scheme}://{host}" + (f":{port}" if port is not None and port != default else "")


def _problem(error: Any) -> str:
    """One validation error as the variable, its value and what is wrong with it."""
    cause = (error.get("ctx") or {}).get("error")
    if isinstance(cause, ValueError) and str(cause).startswith(PREFIX):
        return str(cause)  # a validator's own message names its variable already
    if not error["loc"]:
        return str(error["msg"])
    return f"{variable(str(error['loc'][0]))}={error['input']!r}: {error['msg']}"


class _Given(Settings):
    """Settings read from a given mapping alone: the process environment is not a source."""

    @classmethod
    def settings_customise_sources(cls, settings_cls: type[BaseSettings], init_settings: PydanticBaseSettingsSource,
                                   env_settings: PydanticBaseSettingsSource,
                                   dotenv_settings: PydanticBaseSettingsSource,
                                   file_secret_settings: PydanticBaseSettingsSource,
                                   ) -> tuple[PydanticBaseSettingsSource, ...]:
        return (init_settings,)


def load_settings(env: Mapping[str, str] | None = None) -> Settings:
    """Read and validate the settings from ``env`` (default: the process environment); raise ConfigError
    naming the variable."""
    try:
        if env is None:
            return Settings()  # pydantic-settings reads os.environ
        values = {name: env[variable(name)] for name in Settings.model_fields if env.get(variable(name))}
        given = _Given.model_validate(values)  # the same fields and validators, over the given mapping only
        return Settings.model_construct(given.model_fields_set, **dict(given))
    except ValidationError as exc:
        raise ConfigError("; ".join(_problem(e) for e in exc.errors())) from None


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
    return settings.model_copy(update={"secret_key": generated_secret(settings.data_dir / "secret_key")})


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
