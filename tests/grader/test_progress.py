"""The progress bar: redrawn in place on a terminal, a plain line per tenth in a log."""

from __future__ import annotations

import io

from grader.progress import Progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_log_gets_one_plain_line_per_tenth() -> None:
    stream = io.StringIO()
    bar = Progress(40, stream)
    for _ in range(40):
        bar.advance()
    bar.finish()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 11 and "\r" not in stream.getvalue()
    assert lines[0].startswith("grading [") and " 1/40 " in lines[0] and "/s  ETA " in lines[0]
    assert " 40/40 " in lines[-1] and " in 0:0" in lines[-1]


def test_a_terminal_gets_the_bar_redrawn_in_place() -> None:
    stream = _Terminal()
    bar = Progress(3, stream, width=3)
    for _ in range(3):
        bar.advance()
    bar.finish()
    text = stream.getvalue()
    assert text.count("\r") == 3 and text.endswith("\n") and "[###] 3/3" in text
