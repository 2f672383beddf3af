"""CSV cells a spreadsheet will not run as formulas (OWASP's CSV injection rule), for every CSV the
grader and the service write."""

from __future__ import annotations

_FORMULA = ("=", "+", "-", "@")
_CONTROL = ("\t", "\r")


def safe_cell(text: str) -> str:
    """``text`` with a leading ``'`` when a spreadsheet could read it as a formula.

    That is a cell starting with ``= + - @``, TAB or CR, or with ``= + - @`` after leading whitespace
    (spreadsheets skip spaces, tabs and line breaks before a formula).  Meant for text (names, ids, file
    names, messages); numbers the caller formats itself are written as they are.
    """
    if text.startswith(_CONTROL) or text.lstrip().startswith(_FORMULA):
        return "'" + text
    return text
