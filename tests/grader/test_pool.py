"""The grading pool, with real rendering in real worker processes: equal answers, timeouts, deaths retried."""

from __future__ import annotations

import io
import json
import multiprocessing
import os
import signal
import sys
import threading
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import Any

import pytest

import grader.glsl
import grader.pool
import grader.program
import grader.sprj
import grader.submission
from grader.assignment import Assignment, explanation_order, find_assignment
from grader.grade import Grader
from grader.pool import CRASHED_TEXT, GradingPool
from grader.submission import MAX_FILES
from grader.timing import Budget, process_cpu_seconds
from grader.worker import GradeRequest, serve

from ..conftest import ROOT

EXAMPLE = ROOT / "examples" / "submission"
FIXTURES = Path(__file__).parent / "submission_fixtures"
# CPU seconds per submission: ~20x what a correct one needs here (0.1 s), short enough to wait for twice
# (each timeout costs it twice, and its two workers' replacement).
PROGRAM_TIMEOUT = 2.0
CONFIRMING = "running it again on a fresh worker to confirm"
POOL_MODULE = grader.pool.__file__
# The modules that read student text: the pool's process must never run them.
READERS = {m.__file__ for m in (grader.submission, grader.glsl, grader.sprj, grader.program)}

SYNTAX_ERROR = b"#version 330 core\nout vec4 c;\nvoid main() {\n    c = vec4(1.0)\n}\n"
# A loop llvmpipe cannot finish in seconds: its iterations are capped, but every pixel of every draw pays.
HEAVY_LOOP = """
    float c = color.r;
    for (int i = 0; i < 100000000; i++) { c += sin(c * 1.0001 + float(i)); }
    outColor = vec4(color + 1e-30 * c, 1.0);
}
"""

# The same kind of loop, bounded: about 0.5 s of CPU for the whole grading, and the image unchanged (c stays
# far below what 1e-30 * c could add to a colour in float32).
SLOW_LOOP = """
    float c = color.r;
    for (int i = 0; i < 200; i++) { c += sin(c * 1.0001 + float(i)); }
    outColor = vec4(color + 1e-30 * c, 1.0);
}
"""

Files = list[tuple[str, bytes]]


def example(tag: str = "") -> Files:
    """The example submission's files, read from disk, each with a comment that makes it distinct."""
    suffix = f"\n// {tag}\n".encode() if tag else b""
    return [(p.name, p.read_bytes() + suffix) for p in sorted(EXAMPLE.iterdir())]


def looping(tag: str = "", loop: str = HEAVY_LOOP) -> Files:
    """The example's phong program with a heavy loop before its output is written."""
    fragment = (EXAMPLE / "phong.frag").read_text()
    head = fragment[: fragment.rindex("outColor = vec4(color, 1.0);")]
    return [("phong.vert", (EXAMPLE / "phong.vert").read_bytes()),
            ("phong.frag", (head + loop + f"// {tag}\n").encode())]


def blinn(tag: str = "") -> Files:
    """The example's Blinn-Phong program (it passes every task) on the starter vertex shader."""
    return [("blinn.frag", (EXAMPLE / "blinn.frag").read_bytes() + f"// {tag}\n".encode())]


def mistaken(old: str, new: str, tag: str = "") -> Files:
    """The example's phong program with one catalogued mistake."""
    fragment = (EXAMPLE / "phong.frag").read_text()
    assert old in fragment
    return [("phong.vert", (EXAMPLE / "phong.vert").read_bytes()),
            ("phong.frag", (fragment.replace(old, new) + f"// {tag}\n").encode())]


def confirmations(caplog: pytest.LogCaptureFixture) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == "grader.pool" and CONFIRMING in r.getMessage()]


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


@pytest.mark.timeout(180)
def test_heavy_loop_times_out_once_confirmed_and_the_next_job_grades(
        pool: GradingPool, grader: Grader, caplog: pytest.LogCaptureFixture) -> None:
    before = set(pool.worker_pids())
    doc = pool.grade(looping("timeout"))
    assert doc["status"] == "timeout" and doc["score"] == 0 and doc["bonus_score"] == 0
    assert doc["max_score"] == grader.assignment.max_score
    assert doc["assignment"] == {"id": grader.assignment.id, "version": grader.assignment.version}
    assert all(not t["passed"] for t in doc["tasks"]) and len(doc["tasks"]) == len(grader.assignment.tasks)
    assert [(p["name"], p["status"]) for p in doc["programs"]] == [("phong.frag", "timeout")]
    [message] = [m for m in doc["messages"] if m["severity"] == "error"]
    assert message["file"] == "phong.frag"
    # A one-program submission's share is the whole budget.
    assert message["text"].startswith("phong.frag: grading stopped after 2 s of CPU time on check '")
    assert message["text"].endswith("the shader ran too long (an endless or very heavy loop?)")
    [confirming] = confirmations(caplog)  # the first timeout was run again before it became the verdict
    assert confirming.startswith("job ") and "timeout (phong.frag, step " in confirming
    assert len(pool.worker_pids()) == 2 and set(pool.worker_pids()) != before  # the worker was replaced
    files = example("after timeout")
    assert dumps(pool.grade(files)) == dumps(grader.grade_files(files).to_json())


@pytest.mark.timeout(180)
def test_a_good_program_beside_a_looping_one_keeps_its_points(pool: GradingPool) -> None:
    files = looping("beside") + blinn("beside")
    doc = pool.grade(files)
    assert doc["status"] == "graded"
    assert {p["name"]: p["status"] for p in doc["programs"]} == {"blinn.frag": "graded", "phong.frag": "timeout"}
    assert all(t["passed"] and t["program"] == "blinn.frag" for t in doc["tasks"])
    assert (doc["score"], doc["bonus_score"]) == (5.0, 2.0)
    # blinn.frag runs first (programs run by name) and leaves phong.frag nearly all of the budget.
    [message] = [m["text"] for m in doc["messages"] if m["severity"] == "error"]
    assert message.startswith("phong.frag: grading stopped after ") and " s of CPU time" in message


@pytest.mark.timeout(240)
def test_a_looping_program_leaves_the_programs_after_it_their_share(pool: GradingPool) -> None:
    """Three programs, the first of which loops: it may use only a third of the budget, so the two after it
    are graded (they would be starved if a loop could take the submission's whole budget)."""
    loop = dict(looping("first"))["phong.frag"]
    files = [("a_loop.frag", loop), ("b_blinn.frag", dict(blinn("second"))["blinn.frag"]),
             ("c_phong.frag", (EXAMPLE / "phong.frag").read_bytes())]
    doc = pool.grade(files)
    statuses = {p["name"]: p["status"] for p in doc["programs"]}
    assert statuses == {"a_loop.frag": "timeout", "b_blinn.frag": "graded", "c_phong.frag": "graded"}
    assert (doc["score"], doc["bonus_score"]) == (5.0, 2.0)
    [message] = [m["text"] for m in doc["messages"] if m["severity"] == "error"]
    assert message.startswith("a_loop.frag: grading stopped after 0.7 s of CPU time (its share of the "
                              "submission's 2 s) on check '")


def _kill_on(pool: GradingPool, program: str, times: int, done: threading.Event) -> list[int]:
    """Kill -9 (as the OOM killer would) each worker seen on a check or compile of ``program``, up to
    ``times`` times, until ``done``; the pids killed."""
    killed: list[int] = []
    deadline = time.monotonic() + 120
    while len(killed) < times and not done.is_set() and time.monotonic() < deadline:
        for pid, (_, on, _) in pool.activity().items():
            if on == program and pid not in killed:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:  # that run ended in between
                    continue
                killed.append(pid)
                break
        time.sleep(0.01)
    return killed


def _grade_while_killing(pool: GradingPool, files: Files, program: str, times: int
                         ) -> tuple[dict[str, Any], list[int]]:
    done = threading.Event()
    killed: list[int] = []
    killer = threading.Thread(target=lambda: killed.extend(_kill_on(pool, program, times, done)))
    killer.start()
    try:
        future = pool.submit(files)
        future.add_done_callback(lambda _: done.set())
        doc = future.result(timeout=150)
    finally:
        done.set()
        killer.join()
    return doc, killed


@pytest.mark.timeout(180)
def test_a_worker_killed_mid_job_is_replaced_and_the_job_run_again_for_full_points(
        pool: GradingPool, grader: Grader, caplog: pytest.LogCaptureFixture) -> None:
    files = looping("killed once", SLOW_LOOP) + blinn("killed once")  # correct, and slow enough to be hit
    doc, killed = _grade_while_killing(pool, files, "phong.frag", times=1)
    assert len(killed) == 1
    assert dumps(doc) == dumps(grader.grade_files(files).to_json())
    assert (doc["status"], doc["score"], doc["bonus_score"]) == ("graded", 5.0, 2.0)
    [confirming] = confirmations(caplog)
    assert "worker died (phong.frag, step " in confirming
    pids = pool.worker_pids()
    assert len(pids) == 2 and killed[0] not in pids


@pytest.mark.timeout(180)
def test_a_program_that_kills_its_worker_twice_ends_crashed_and_its_siblings_are_graded(
        pool: GradingPool, caplog: pytest.LogCaptureFixture) -> None:
    files = looping("killed twice") + blinn("killed twice")
    doc, killed = _grade_while_killing(pool, files, "phong.frag", times=3)
    assert len(killed) == 2  # the third run skips phong.frag
    assert doc["status"] == "graded"
    assert {p["name"]: p["status"] for p in doc["programs"]} == {"blinn.frag": "graded", "phong.frag": "crashed"}
    assert (doc["score"], doc["bonus_score"]) == (5.0, 2.0)
    [message] = [m for m in doc["messages"] if m["severity"] == "error"]
    assert message["file"] == "phong.frag" and message["text"].startswith(f"phong.frag: {CRASHED_TEXT} ")
    assert message["text"].endswith("; it was not graded")
    assert len(confirmations(caplog)) == 1
    pids = pool.worker_pids()
    assert len(pids) == 2 and not set(killed) & set(pids)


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
    with GradingPool(find_assignment("exercise4"), workers=1, program_timeout=30,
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


@pytest.mark.timeout(600)
def test_sixty_mixed_jobs_with_loops_and_kills_each_get_exactly_one_answer(grader: Grader) -> None:
    """Correct shaders, syntax errors, invalid uploads, loops and workers killed mid-job, all submitted at
    once: every job gets one answer, a job whose worker was killed once is graded as if it never was,
    and every document but the loops' is byte-identical to in-process grading."""
    kinds = (["graded"] * 11 + ["compile_error"] * 5 + ["invalid_submission"] * 2 + ["timeout", "killed"]) * 3
    jobs: list[tuple[str, Files]] = []
    for i, kind in enumerate(kinds):
        if kind == "graded":
            jobs.append((kind, example(f"variant {i % 10}")))
        elif kind == "compile_error":
            jobs.append((kind, [("phong.frag", SYNTAX_ERROR + f"// job {i}\n".encode())]))
        elif kind == "invalid_submission":
            jobs.append((kind, [("notes.txt", f"job {i}".encode())]))
        elif kind == "timeout":
            jobs.append((kind, looping(f"job {i}")))
        else:
            jobs.append((kind, looping(f"job {i}", SLOW_LOOP)))
    # A fresh pool numbers its jobs 1, 2, ... in submission order; the killer takes down the worker of
    # each "killed" job once, while it is on a check.
    victims = {i + 1 for i, (kind, _) in enumerate(jobs) if kind == "killed"}
    killed: set[int] = set()
    calls = [0] * len(jobs)
    with GradingPool(find_assignment("exercise4"), workers=2, program_timeout=2.0) as big:
        futures = [big.submit(files) for _, files in jobs]
        for index, future in enumerate(futures):
            future.add_done_callback(lambda _, index=index: calls.__setitem__(index, calls[index] + 1))
        while not all(f.done() for f in futures):
            for pid, (job_id, program, step) in big.activity().items():
                if job_id in victims and job_id not in killed and program is not None and step != "compile":
                    killed.add(job_id)
                    os.kill(pid, signal.SIGKILL)
            time.sleep(0.01)
        documents = [f.result() for f in futures]
        assert len(big.worker_pids()) == 2
    assert killed == victims
    assert calls == [1] * len(jobs)
    assert [d["status"] for d in documents] == [kind if kind != "killed" else "graded" for kind, _ in jobs]
    expected: dict[str, str] = {}
    for (kind, files), doc in zip(jobs, documents, strict=True):
        if kind != "timeout":
            key = repr(files)
            if key not in expected:
                expected[key] = dumps(grader.grade_files(files).to_json())
            assert dumps(doc) == expected[key]


@pytest.mark.timeout(60)
def test_an_oversized_source_is_refused_by_the_worker_as_in_process(pool: GradingPool, grader: Grader) -> None:
    files = [("phong.frag", b"// padding\n" * 7000)]  # 77 KB, over the 64 KiB per-source limit
    doc = pool.grade(files)
    assert doc["status"] == "invalid_submission" and "phong.frag" in doc["messages"][0]["text"]
    assert dumps(doc) == dumps(grader.grade_files(files).to_json())


@pytest.mark.timeout(60)
def test_an_upload_of_too_many_files_is_refused_on_its_count_alone(pool: GradingPool) -> None:
    future = pool.submit([(f"f{i}.frag", b"") for i in range(MAX_FILES + 1)])
    assert future.done()  # answered in this process, no worker involved
    doc = future.result()
    assert doc["status"] == "invalid_submission"
    assert doc["messages"] == [{"severity": "error", "text": f"the upload holds {MAX_FILES + 1} files; at most "
                                f"{MAX_FILES} are read"}]


def _zipped(files: Files) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in files:
            archive.writestr(f"handin/{name}", data)
    return buffer.getvalue()


@pytest.mark.timeout(180)
def test_the_pools_process_never_parses_a_students_files(grader: Grader) -> None:
    """Every function the pool's process (its caller's thread and the watchdog threads) runs while grading
    uploads of each form is recorded: none of them is in a module that reads student text."""
    uploads = [example("parsed"), [("handin.zip", _zipped(example("zipped")))],
               [(p.name, p.read_bytes()) for p in [FIXTURES / "Phong.sprj", *FIXTURES.glob("shaders/*")]],
               [("phong.frag", SYNTAX_ERROR)], [("notes.txt", b"")],
               [("phong.frag", b"uniform " * 2000)]]  # slow to scan (issue 12): not compared in-process below
    seen: set[str] = set()
    watching = threading.Event()

    def profile(frame: FrameType, event: str, _: object) -> None:
        if event == "call" and watching.is_set():
            seen.add(frame.f_code.co_filename)

    threading.setprofile(profile)  # for the watchdog threads, started by the pool
    try:
        with GradingPool(find_assignment("exercise4"), workers=1, program_timeout=PROGRAM_TIMEOUT) as small:
            watching.set()
            sys.setprofile(profile)
            try:
                documents = [small.submit(files).result(timeout=120) for files in uploads]
            finally:
                sys.setprofile(None)
                watching.clear()
    finally:
        threading.setprofile(None)
    assert POOL_MODULE in seen  # the recording worked
    assert not READERS & seen
    for files, doc in zip(uploads[:-1], documents, strict=False):
        assert dumps(doc) == dumps(grader.grade_files(files).to_json())
    assert documents[-1]["status"] != "graded"


@pytest.mark.timeout(120)
def test_the_worker_reports_every_step_then_where_the_graders_own_work_begins(assignment: Assignment) -> None:
    """The protocol the watchdog's budget rests on: the programs, each compile and check, then the
    hints step before the document, so the hints (the grader's work) are never counted as the student's."""
    mp = multiprocessing.get_context("spawn")
    parent, child = mp.Pipe()
    worker = mp.Process(target=serve, args=(child, [str(find_assignment("exercise4"))], None, None), daemon=True)
    worker.start()
    child.close()
    try:
        assert parent.poll(90)
        assert parent.recv()[0] == "ready"
        files = mistaken("reflect(-L, N)", "reflect(L, N)", "protocol")
        parent.send((7, GradeRequest(assignment.id, assignment.version, files=tuple(files)), {}))
        messages = []
        while not messages or messages[-1][0] not in ("done", "failed"):
            assert parent.poll(90)
            messages.append(parent.recv())
        parent.send(None)
        worker.join(30)
    finally:
        if worker.is_alive():
            worker.kill()
    assert {job_id for _, job_id, _ in messages} == {7}
    assert messages[0] == ("programs", 7, ["phong.frag"])
    steps = [payload for kind, _, payload in messages[1:-1]]
    assert [kind for kind, _, _ in messages[1:-1]] == ["progress"] * len(steps)
    # Tasks run in the order that lets a task's leaks be charged to the tasks that explain them.
    checks = [("phong.frag", f"{task.id}: {check.name}")
              for task in explanation_order(assignment.tasks) for check in task.checks]
    assert steps == [("phong.frag", "compile"), *checks, (None, "hints")]
    kind, _, document = messages[-1]
    assert kind == "done"
    assert any(t["hint"] is not None for t in document["tasks"])  # there were hints to work out


def test_a_budget_gives_each_program_an_equal_share_of_what_is_left() -> None:
    budget = Budget(6.0)
    programs = ("a.frag", "b.frag", "c.frag")
    assert budget.share(programs, "a.frag", {}) == 2.0
    assert budget.share(programs, "b.frag", {"a.frag": 0.5}) == 2.75  # a quick program leaves its time on
    assert budget.share(programs, "c.frag", {"a.frag": 0.5, "b.frag": 2.75}) == 2.75
    budget.charged["b.frag"] = 2.75  # b.frag used up its share twice: not run again, charged at its place
    assert budget.share(programs, "a.frag", {}) == 3.0
    assert budget.share(programs, "c.frag", {"a.frag": 0.5}) == 2.75
    budget.charged["a.frag"] = 6.0
    assert budget.share(programs, "c.frag", {}) == 0.0


def test_the_cpu_clock_counts_every_thread_of_a_process() -> None:
    spent: list[float] = []

    def spin() -> None:
        start = time.thread_time()
        total = 0
        for i in range(3_000_000):
            total += i * i
        spent.append(time.thread_time() - start)

    tick = os.sysconf("SC_CLK_TCK")

    def times() -> int:  # times(2): the same kernel counters, children reaped included, in clock ticks
        return round(sum(os.times()[:4]) * tick)

    before = times()
    thread = threading.Thread(target=spin)
    thread.start()
    thread.join()
    reading = round(process_cpu_seconds(os.getpid()) * tick)
    after = times()
    assert before <= reading <= after
    assert reading - before >= spent[0] * tick - 1  # the other thread's work, to within the last tick


def _folder_files(folder: Path) -> Files:
    return [(p.name, p.read_bytes()) for p in sorted(folder.iterdir()) if p.suffix in (".vert", ".frag")]


@pytest.mark.timeout(300)
def test_a_pool_of_two_assignments_grades_each_with_its_own_and_refuses_another_version(tmp_path: Path) -> None:
    fifth = ROOT / "tests" / "corpus_exercise5" / "correct" / "handout_canonical"
    with GradingPool([find_assignment("exercise4"), find_assignment("exercise5")], workers=1,
                     program_timeout=30) as both:
        fourth_doc = both.submit(example(), assignment="exercise4").result(timeout=240)
        fifth_doc = both.submit(_folder_files(fifth), assignment="exercise5").result(timeout=240)
        with pytest.raises(ValueError, match="name the assignment"):
            both.submit(example())
        stale = both.submit(example(), assignment="exercise5", version="0+000000000000")
        with pytest.raises(grader.pool.AssignmentMismatch, match="version 0\\+000000000000"):
            stale.result(timeout=240)
        again = both.submit(_folder_files(fifth), assignment="exercise5").result(timeout=240)
    assert fourth_doc["assignment"]["id"] == "exercise4" and all(t["passed"] for t in fourth_doc["tasks"])
    assert fifth_doc["assignment"] == {"id": "exercise5", "version": both.assignments["exercise5"].version}
    assert [t["id"] for t in fifth_doc["tasks"]] == ["spot", "attenuation", "toon", "rim"]
    assert fifth_doc["status"] == "graded" and all(t["passed"] for t in fifth_doc["tasks"])
    assert again["score"] == fifth_doc["score"]  # the refusal cost the worker nothing
