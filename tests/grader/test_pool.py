"""The grading pool, with real rendering in real worker processes: equal answers, timeouts, crashes."""

from __future__ import annotations

import json
import os
import signal
import time
from collections.abc import Iterator
from concurrent.futures import Future
from typing import Any

import pytest

from grader.assignment import find_assignment
from grader.grade import Grader
from grader.pool import CRASHED_TEXT, GradingPool

from ..conftest import ROOT

EXAMPLE = ROOT / "examples" / "submission"
PROGRAM_TIMEOUT = 4.0  # seconds per program: ~20x what a correct program needs here, short enough to wait for

SYNTAX_ERROR = b"#version 330 core\nout vec4 c;\nvoid main() {\n    c = vec4(1.0)\n}\n"
# A loop llvmpipe cannot finish in seconds: its iterations are capped, but every pixel of every draw pays.
HEAVY_LOOP = """
    float c = color.r;
    for (int i = 0; i < 100000000; i++) { c += sin(c * 1.0001 + float(i)); }
    outColor = vec4(color + 1e-30 * c, 1.0);
}
"""

Files = list[tuple[str, bytes]]


def example(tag: str = "") -> Files:
    """The example submission's files, read from disk, each with a comment that makes it distinct."""
    suffix = f"\n// {tag}\n".encode() if tag else b""
    return [(p.name, p.read_bytes() + suffix) for p in sorted(EXAMPLE.iterdir())]


def looping(tag: str = "") -> Files:
    """The example's phong program with a heavy loop before its output is written."""
    fragment = (EXAMPLE / "phong.frag").read_text()
    head = fragment[: fragment.rindex("outColor = vec4(color, 1.0);")]
    return [("phong.vert", (EXAMPLE / "phong.vert").read_bytes()),
            ("phong.frag", (head + HEAVY_LOOP + f"// {tag}\n").encode())]


@pytest.fixture(scope="module")
def pool() -> Iterator[GradingPool]:
    with GradingPool(find_assignment("exercise4"), workers=2, program_timeout=PROGRAM_TIMEOUT) as p:
        yield p


def dumps(document: dict[str, Any]) -> str:
    return json.dumps(document, indent=2)


@pytest.mark.timeout(120)
def test_pool_answers_like_an_in_process_grader(pool: GradingPool, grader: Grader) -> None:
    files = example()
    assert dumps(pool.grade(files)) == dumps(grader.grade_files(files).to_json())
    syntax = [("phong.frag", SYNTAX_ERROR)]
    assert dumps(pool.grade(syntax)) == dumps(grader.grade_files(syntax).to_json())


@pytest.mark.timeout(120)
def test_heavy_loop_times_out_and_the_next_job_grades(pool: GradingPool, grader: Grader) -> None:
    before = set(pool.worker_pids())
    doc = pool.grade(looping("timeout"))
    assert doc["status"] == "timeout" and doc["score"] == 0 and doc["bonus_score"] == 0
    assert doc["max_score"] == grader.assignment.max_score
    assert doc["assignment"] == {"id": grader.assignment.id, "version": grader.assignment.version}
    assert all(not t["passed"] for t in doc["tasks"]) and len(doc["tasks"]) == len(grader.assignment.tasks)
    assert [(p["name"], p["status"]) for p in doc["programs"]] == [("phong.frag", "timeout")]
    [message] = [m for m in doc["messages"] if m["severity"] == "error"]
    assert message["file"] == "phong.frag"
    assert message["text"].startswith("phong.frag: grading stopped after 4 s on check '")
    assert message["text"].endswith("the shader ran too long (an endless or very heavy loop?)")
    assert len(pool.worker_pids()) == 2 and set(pool.worker_pids()) != before  # one worker was replaced
    files = example("after timeout")
    assert dumps(pool.grade(files)) == dumps(grader.grade_files(files).to_json())


@pytest.mark.timeout(120)
def test_a_good_program_beside_a_looping_one_keeps_its_points(pool: GradingPool) -> None:
    files = looping("beside") + [("blinn.frag", (EXAMPLE / "blinn.frag").read_bytes() + b"// beside\n")]
    doc = pool.grade(files)
    assert doc["status"] == "graded"
    assert {p["name"]: p["status"] for p in doc["programs"]} == {"blinn.frag": "graded", "phong.frag": "timeout"}
    assert all(t["passed"] and t["program"] == "blinn.frag" for t in doc["tasks"])
    assert (doc["score"], doc["bonus_score"]) == (5.0, 2.0)
    assert any(m["severity"] == "error" and m["text"].startswith("phong.frag: grading stopped after 4 s")
               for m in doc["messages"])


def _kill_when_busy(pool: GradingPool, not_pid: int | None = None) -> int:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        busy = [pid for pid in pool.busy() if pid != not_pid]
        if busy:
            time.sleep(0.3)  # well inside the draw, long before the timeout
            os.kill(busy[0], signal.SIGKILL)
            return busy[0]
        time.sleep(0.05)
    raise AssertionError("no worker took the job")


@pytest.mark.timeout(120)
def test_a_worker_killed_mid_job_ends_its_program_as_crashed(pool: GradingPool) -> None:
    future = pool.submit(looping("crash"))
    pid = _kill_when_busy(pool)
    doc = future.result(timeout=60)
    assert doc["status"] == "crashed" and doc["score"] == 0
    assert [(p["name"], p["status"]) for p in doc["programs"]] == [("phong.frag", "crashed")]
    assert any(m["severity"] == "error" and m["text"].startswith(f"phong.frag: {CRASHED_TEXT}")
               for m in doc["messages"])
    pids = pool.worker_pids()
    assert len(pids) == 2 and pid not in pids
    assert pool.grade(example("after crash"))["status"] == "graded"


@pytest.mark.timeout(180)
def test_a_second_death_on_the_same_job_ends_it_as_crashed(pool: GradingPool) -> None:
    fragment = dict(looping("twice"))["phong.frag"]
    future = pool.submit(looping("twice") + [("blinn.frag", fragment + b"// second program\n")])
    first = _kill_when_busy(pool)
    second = _kill_when_busy(pool, not_pid=first)
    doc = future.result(timeout=60)
    assert doc["status"] == "crashed" and doc["messages"] == [{"severity": "error", "text": CRASHED_TEXT}]
    pids = pool.worker_pids()
    assert len(pids) == 2 and first not in pids and second not in pids


@pytest.mark.timeout(180)
def test_twenty_mixed_concurrent_jobs_each_get_exactly_one_answer(pool: GradingPool, grader: Grader) -> None:
    jobs: list[tuple[str, Files]] = []
    for i in range(20):
        kind = ("graded", "graded", "compile_error", "invalid_submission", "graded")[i % 5] if i not in (7, 15) \
            else "timeout"
        if kind == "graded":
            jobs.append((kind, example(f"job {i}")))
        elif kind == "compile_error":
            jobs.append((kind, [("phong.frag", SYNTAX_ERROR + f"// job {i}\n".encode())]))
        elif kind == "invalid_submission":
            jobs.append((kind, [("notes.txt", f"job {i}".encode())]))
        else:
            jobs.append((kind, looping(f"job {i}")))
    calls = [0] * len(jobs)

    def counter(index: int) -> Any:
        def count(_: Future[dict[str, Any]]) -> None:
            calls[index] += 1
        return count

    futures = [pool.submit(files) for _, files in jobs]
    for index, future in enumerate(futures):
        future.add_done_callback(counter(index))
    documents = [f.result(timeout=150) for f in futures]
    assert calls == [1] * len(jobs)
    assert [d["status"] for d in documents] == [kind for kind, _ in jobs]
    for (kind, files), doc in zip(jobs, documents, strict=True):
        if kind != "timeout":
            assert dumps(doc) == dumps(grader.grade_files(files).to_json())
    assert len(pool.worker_pids()) == 2


@pytest.mark.timeout(120)
def test_workers_are_recycled_and_close_leaves_no_process(grader: Grader) -> None:
    with GradingPool(find_assignment("exercise4"), workers=1, max_jobs_per_worker=2) as small:
        first = small.worker_pids()
        documents = [small.grade(example(f"recycle {i}")) for i in range(3)]
        assert [d["status"] for d in documents] == ["graded"] * 3
        assert dumps(documents[2]) == dumps(grader.grade_files(example("recycle 2")).to_json())
        last = small.worker_pids()
        assert len(last) == 1 and last != first
    with pytest.raises(RuntimeError):
        small.submit(example())
    for pid in first + last:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)  # reaped: not even a zombie is left


MEMORY_HOG = """
    float big[4000000];
    for (int i = 0; i < 4000000; i += 97) { big[i] = float(i) * color.r; }
    outColor = vec4(color + 1e-30 * big[int(gl_FragCoord.x) * 1000], 1.0);
}
"""
GIB = 1024 ** 3


@pytest.mark.timeout(180)
def test_a_memory_hungry_shader_is_stopped_by_the_workers_address_space_cap(grader: Grader) -> None:
    fragment = (EXAMPLE / "phong.frag").read_text()
    hog = fragment[: fragment.rindex("outColor = vec4(color, 1.0);")] + MEMORY_HOG
    with GradingPool(find_assignment("exercise4"), workers=1, program_timeout=90,
                     address_space=GIB + GIB // 2) as small:
        [pid] = small.worker_pids()
        with open(f"/proc/{pid}/limits") as fh:
            limits = {line[:26].strip(): line[26:].split() for line in fh}
        assert limits["Max address space"][:2] == [str(GIB + GIB // 2)] * 2
        assert limits["Max core file size"][:2] == ["0", "0"]
        doc = small.grade([("phong.frag", hog.encode())])
        assert doc["status"] in ("crashed", "timeout")
        assert any(m["severity"] == "error" and m["text"].startswith("phong.frag: ") for m in doc["messages"])
        assert len(small.worker_pids()) == 1
        files = example("after the memory hog")
        assert dumps(small.grade(files)) == dumps(grader.grade_files(files).to_json())


@pytest.mark.timeout(400)
def test_two_hundred_mixed_jobs_with_loops_and_crashes_each_get_exactly_one_answer(grader: Grader) -> None:
    """Correct shaders, syntax errors, invalid uploads, loops and workers killed mid-job, all submitted at
    once: every job gets one answer, and every correct one is byte-identical to in-process grading."""
    kinds = (["graded"] * 11 + ["compile_error"] * 5 + ["invalid_submission"] * 2 + ["timeout", "crashed"]) * 10
    jobs: list[tuple[str, Files]] = []
    for i, kind in enumerate(kinds):
        if kind == "graded":
            jobs.append((kind, example(f"variant {i % 10}")))
        elif kind == "compile_error":
            jobs.append((kind, [("phong.frag", SYNTAX_ERROR + f"// job {i}\n".encode())]))
        elif kind == "invalid_submission":
            jobs.append((kind, [("notes.txt", f"job {i}".encode())]))
        else:
            jobs.append((kind, looping(f"job {i}")))
    # A fresh pool numbers its jobs 1, 2, ... in submission order; the killer takes down the worker of
    # each "crashed" job once, mid-draw.
    victims = {i + 1 for i, (kind, _) in enumerate(jobs) if kind == "crashed"}
    killed: set[int] = set()
    calls = [0] * len(jobs)
    with GradingPool(find_assignment("exercise4"), workers=2, program_timeout=2.0) as big:
        futures = [big.submit(files) for _, files in jobs]
        for index, future in enumerate(futures):
            future.add_done_callback(lambda _, index=index: calls.__setitem__(index, calls[index] + 1))
        while not all(f.done() for f in futures):
            for pid, (job_id, seconds) in big.busy().items():
                if job_id in victims and job_id not in killed and seconds > 0.3:
                    killed.add(job_id)
                    os.kill(pid, signal.SIGKILL)
            time.sleep(0.02)
        documents = [f.result() for f in futures]
        assert len(big.worker_pids()) == 2
    assert killed == victims
    assert calls == [1] * len(jobs)
    assert [d["status"] for d in documents] == [kind for kind, _ in jobs]
    expected: dict[str, str] = {}
    for (kind, files), doc in zip(jobs, documents, strict=True):
        if kind in ("graded", "compile_error", "invalid_submission"):
            key = repr(files)
            if key not in expected:
                expected[key] = dumps(grader.grade_files(files).to_json())
            assert dumps(doc) == expected[key]


@pytest.mark.timeout(60)
def test_an_oversized_source_is_refused_before_it_reaches_a_worker(pool: GradingPool, grader: Grader) -> None:
    files = [("phong.frag", b"// padding\n" * 7000)]  # 77 KB, over the 64 KiB per-source limit
    future = pool.submit(files)
    assert future.done()  # answered in this process, no worker involved
    doc = future.result()
    assert doc["status"] == "invalid_submission" and "phong.frag" in doc["messages"][0]["text"]
    assert dumps(doc) == dumps(grader.grade_files(files).to_json())
