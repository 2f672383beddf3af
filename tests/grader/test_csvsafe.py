"""The CSV cell neutraliser follows OWASP's rule, and what a spreadsheet reads as plain text stays as it was."""

from __future__ import annotations

import pytest

from grader.csvsafe import safe_cell


@pytest.mark.parametrize("text", ["=1+2", "+1", "-2+3", "@SUM(A1)", "\t=1+2", "\r=1+2", "\t", "\rplain",
                                  " =1+2", "  @SUM(A1)", "\n-1", " \t+1", "=HYPERLINK(\"http://x\")"])
def test_a_cell_a_spreadsheet_could_run_gets_a_leading_apostrophe(text: str) -> None:
    assert safe_cell(text) == "'" + text


@pytest.mark.parametrize("text", ["", "alice", "Ann Lee", "101", "a=b", "x-1", "e@example.org", " alice", "'=1"])
def test_plain_text_is_left_as_it_is(text: str) -> None:
    assert safe_cell(text) == text
