"""Reading TOML data files with validation errors that name the file and the key."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from grader.errors import AssignmentError

Table = dict[str, Any]


def read_toml(path: Path) -> Table:
    """Parse a TOML file; syntax errors become AssignmentError naming the file."""
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise AssignmentError(str(path), "", "file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise AssignmentError(str(path), "", f"invalid TOML: {exc}") from None


class Reader:
    """Typed access to one table of a data file; every failure names the file and dotted key."""

    def __init__(self, path: Path, table: Table, prefix: str = "") -> None:
        self.path = path
        self.table = table
        self.prefix = prefix

    def key(self, name: str) -> str:
        """The dotted key of ``name`` inside this table."""
        return f"{self.prefix}.{name}" if self.prefix else name

    def fail(self, name: str, problem: str) -> AssignmentError:
        """An error about key ``name``."""
        return AssignmentError(str(self.path), self.key(name), problem)

    def has(self, name: str) -> bool:
        """Whether the key is present."""
        return name in self.table

    def raw(self, name: str, default: Any = ...) -> Any:
        """The value, or ``default`` (a missing key without default is an error)."""
        if name not in self.table:
            if default is ...:
                raise self.fail(name, "missing required key")
            return default
        return self.table[name]

    def text(self, name: str, default: Any = ...) -> str:
        """A string value."""
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.fail(name, f"expected a string, got {value!r}")
        return value

    def flag(self, name: str, default: Any = ...) -> bool:
        """A boolean value."""
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise self.fail(name, f"expected true or false, got {value!r}")
        return value

    def number(self, name: str, default: Any = ..., minimum: float | None = None,
               maximum: float | None = None) -> float:
        """A number, optionally within bounds."""
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(name, f"expected a number, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.fail(name, f"must be at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise self.fail(name, f"must be at most {maximum}, got {value}")
        return float(value)

    def integer(self, name: str, default: Any = ..., minimum: int | None = None) -> int:
        """An integer value."""
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(name, f"expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.fail(name, f"must be at least {minimum}, got {value}")
        return value

    def vector(self, name: str, size: int, default: Any = ...) -> tuple[float, ...]:
        """A list of ``size`` numbers."""
        value = self.raw(name, default)
        return check_vector(self, name, value, size)

    def strings(self, name: str, default: Any = ...) -> tuple[str, ...]:
        """A list of strings."""
        value = self.raw(name, default)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(name, f"expected a list of strings, got {value!r}")
        return tuple(value)

    def sub(self, name: str, default: Any = ...) -> Reader:
        """A nested table."""
        value = self.raw(name, default)
        if not isinstance(value, dict):
            raise self.fail(name, f"expected a table, got {value!r}")
        return Reader(self.path, value, self.key(name))

    def tables(self, name: str, default: Any = ...) -> list[Reader]:
        """An array of tables."""
        value = self.raw(name, default)
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.fail(name, "expected an array of tables")
        return [Reader(self.path, v, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]

    def only(self, *allowed: str) -> None:
        """Reject keys other than ``allowed`` (catches typos in data files)."""
        for name in self.table:
            if name not in allowed:
                raise self.fail(name, f"unknown key (expected one of: {', '.join(allowed)})")


def check_vector(reader: Reader, name: str, value: Any, size: int) -> tuple[float, ...]:
    """Validate a list of ``size`` numbers."""
    ok = isinstance(value, list) and len(value) == size and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    if not ok:
        raise reader.fail(name, f"expected a list of {size} numbers, got {value!r}")
    return tuple(float(v) for v in value)
