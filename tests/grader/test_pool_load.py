"""Verdicts that do not depend on the machine's load: the pool beside CPU hogs that oversubscribe the cores.

Budgets are on the workers' CPU time, so a busy machine makes grading slower but changes no document; and
a real endless loop still ends as ``timeout`` by its CPU budget, not by the wall-clock backstop.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

from grader.assignment import find_assignment
from grader.grade import Grader
from grader.pool import GradingPool

from .test_pool import (
    SLOW_LOOP,
    SYNTAX_ERROR,
    Files,
    blinn,
    confirmations,
    dumps,
    example,
    looping,
    mistaken,
)

# Busy processes, twice the cores this may use: with the pool's two workers the cores are oversubscribed
# at least three times over, so a worker gets at most a third of a core and a wall-clock limit equal to
# the CPU budget would end a run at a third of it (eight hogs proved nothing more, at twice the wall time).
HOGS = 2 * len(os.sched_getaffinity(0))
# CPU seconds per submission: 4x what the slowest correct submission here needs (about 0.5 s).
PROGRAM_TIMEOUT_LOADED = 2.0


@contextmanager
def cpu_hogs(count: int = HOGS) -> Iterator[list[subprocess.Popen[bytes]]]:
    """``count`` processes that spin on the CPU until the block ends (always killed, even on failure)."""
    hogs: list[subprocess.Popen[bytes]] = []
    try:
        for _ in range(count):
            hogs.append(subprocess.Popen([sys.executable, "-c", "while True: pass"]))
        yield hogs
    finally:
        for hog in hogs:
            hog.kill()
        for hog in hogs:
            hog.wait()


@pytest.fixture(scope="module")
def pool() -> Iterator[GradingPool]:
    """One pool for the module (a worker's start and warm-up is seconds of CPU, several times over beside
    the hogs)."""
    with GradingPool(find_assignment("exercise4"), workers=2, program_timeout=PROGRAM_TIMEOUT_LOADED) as p:
        yield p


def grade_all(pool: GradingPool, submissions: list[Files]) -> list[str]:
    """Submit every submission at once; their documents, in order."""
    futures = [pool.submit(files) for files in submissions]
    return [dumps(f.result(timeout=400)) for f in futures]


@pytest.mark.timeout(900)
def test_documents_graded_beside_cpu_hogs_are_byte_identical_to_those_graded_alone(
        pool: GradingPool, grader: Grader) -> None:
    submissions = [
        example("load"),  # two programs, every task passed
        mistaken("reflect(-L, N)", "reflect(L, N)", "load"),  # failing, with a hint
        mistaken("/ (d * d)", "/ d", "load"),  # failing the point light, with another hint
        mistaken("max(dot(N, L), 0.0)", "dot(N, L) * 0.5 + 0.5", "load"),  # failing, no catalogued mistake
        looping("load", SLOW_LOOP) + blinn("load"),  # correct but slow: about 0.5 s of CPU
        example("three") + [("other.frag", dict(blinn("three"))["blinn.frag"])],  # three shares of the budget
        [("phong.frag", SYNTAX_ERROR)],
    ]
    alone = grade_all(pool, submissions)
    with cpu_hogs() as hogs:
        loaded = grade_all(pool, submissions)
        assert all(hog.poll() is None for hog in hogs)  # they spun the whole time
    assert loaded == alone
    assert alone == [dumps(grader.grade_files(files).to_json()) for files in submissions]
    assert '"id": "reflect_sign"' in alone[1] and '"id": "linear_falloff"' in alone[2]


@pytest.mark.timeout(900)
def test_an_endless_loop_beside_cpu_hogs_ends_as_timeout_by_its_cpu_budget(
        pool: GradingPool, grader: Grader, caplog: pytest.LogCaptureFixture) -> None:
    with cpu_hogs():
        alone, beside = pool.submit(looping("endless")), pool.submit(looping("endless beside") + blinn("beside"))
        after = example("after the loops")
        documents = [alone.result(timeout=600), beside.result(timeout=600), pool.grade(after)]
    errors = []
    for doc in documents[:2]:
        assert {p["name"]: p["status"] for p in doc["programs"]}["phong.frag"] == "timeout"
        [message] = [m["text"] for m in doc["messages"] if m["severity"] == "error"]
        # Stopped by CPU time, so well within the wall-clock backstop (whose message says "wall-clock").
        assert message.startswith("phong.frag: grading stopped after ") and " s of CPU time" in message
        assert message.endswith("the shader ran too long (an endless or very heavy loop?)")
        errors.append(message)
    assert documents[0]["status"] == "timeout"
    assert errors[0].startswith("phong.frag: grading stopped after 2 s of CPU time on check '")
    assert (documents[1]["status"], documents[1]["score"], documents[1]["bonus_score"]) == ("graded", 5.0, 2.0)
    assert dumps(documents[2]) == dumps(grader.grade_files(after).to_json())
    assert len(confirmations(caplog)) == 2  # each loop was confirmed on a fresh worker
