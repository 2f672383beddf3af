"""Pool throughput against the floor and the naive baseline, side by side in one run.

Run: .venv/bin/python benchmarks/throughput.py [--runs 15] [--batch 50] [--latency 20] [--naive 10]

1. the floor: median seconds to grade the example in one warm process (threads=1), with its breakdown;
2. the pool (workers = cores): submissions per second for ``--batch`` distinct submissions submitted at
   once, and single-submission latency p50/p95 on an idle pool;
3. the mixed pool workload: 7 failing : 3 passing submissions, each a different corpus case (students
   mostly hand in failing work, which costs isolation renders and hints), submitted at once;
4. the naive baseline: a loop starting one fresh Python process per submission that creates its own GL
   context and grades in-process (no pool), run for ``--naive`` submissions and extrapolated to the batch.

Every submission is the example with a unique comment on every source, so no cache can answer.  llvmpipe
runs with one thread everywhere (``create_context`` pins it; the CLI and the workers use the default 1).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

# Measure this tree's grader, whichever one the environment has installed (the workers inherit the path).
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(1, str(Path(__file__).resolve().parent))
from batch_throughput import batch_figures  # noqa: E402  (a sibling script, not a package)

from grader.assignment import find_assignment, load_assignment  # noqa: E402
from grader.grade import Grader  # noqa: E402
from grader.pool import GradingPool  # noqa: E402
from grader.timing import PHASES  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "submission"
CORPUS = ROOT / "tests" / "corpus"
Files = list[tuple[str, bytes]]

# The mixed workload: typical mistakes (each fails at least one task) and complete correct submissions, 7 : 3.
MIXED_FAILING = ("mistakes/reflect_l_n", "mistakes/unclamped_n_dot_l", "mistakes/no_fragment_renormalisation",
                 "mistakes/specular_tinted_by_k_d", "mistakes/point_linear_falloff",
                 "mistakes/ambient_times_light_color", "mistakes/camera_position_ignored")
MIXED_PASSING = ("correct/phong_and_blinn_two_programs", "correct/directional_blinn_point_phong",
                 "correct/three_programs")  # every task passes, the bonus ones too


def variant(tag: str) -> Files:
    """The example's files with a comment that makes this copy unique."""
    return [(p.name, p.read_bytes() + f"\n// run {tag}\n".encode()) for p in sorted(EXAMPLE.iterdir())]


def floor(runs: int, tag: str) -> float:
    """Print the warm in-process breakdown; return the median seconds per submission."""
    assignment = load_assignment(find_assignment("exercise4"))
    grader = Grader(assignment, threads=1)
    grader.grade_files(variant(f"{tag}-warm"))
    totals: list[float] = []
    phases: dict[str, list[float]] = {p: [] for p in PHASES}
    for i in range(runs):
        files = variant(f"{tag}-floor-{i}")
        grader.timings.reset()
        start = time.perf_counter()
        result = grader.grade_files(files)
        totals.append(time.perf_counter() - start)
        assert result.status == "graded", result.dumps()
        for p in PHASES:
            phases[p].append(grader.timings.seconds[p])
    print(f"renderer: {grader.gl.info.describe()}")
    grader.close()
    median = statistics.median(totals)
    print(f"floor (warm, in-process, {runs} runs): median {median:.4f} s")
    for p in PHASES:
        print(f"  {p:<11} {statistics.median(phases[p]) * 1000:8.1f} ms")
    return median


def corpus_case(case: str, tag: str) -> Files:
    """A corpus case's files with a comment that makes this copy unique."""
    folder = CORPUS / case
    return [(p.name, p.read_bytes() + f"\n// run {tag}\n".encode())
            for p in sorted(folder.iterdir()) if p.is_file() and p.name != "expect.toml"]


def mixed(batch: int, tag: str) -> list[tuple[str, Files]]:
    """``batch`` distinct (case, submission) pairs, 7 failing for every 3 passing, interleaved."""
    cycle = [*MIXED_FAILING, *MIXED_PASSING]
    order = [cycle[i] for i in (0, 7, 1, 2, 8, 3, 4, 9, 5, 6)]
    cases = [order[i % len(order)] for i in range(batch)]
    return [(case, corpus_case(case, f"{tag}-mixed-{i}")) for i, case in enumerate(cases)]


def _fails_a_task(document: dict[str, object], case: str) -> bool:
    """Whether the document fails a task, checked against the case's own expectation."""
    expect = tomllib.loads((CORPUS / case / "expect.toml").read_text(encoding="utf-8"))
    tasks = {t["id"]: t["passed"] for t in document["tasks"]}  # type: ignore[attr-defined]
    assert all(tasks[t] for t in expect.get("pass", [])) and not any(tasks[t] for t in expect.get("fail", [])), case
    return not all(tasks.values())


def mixed_figure(cores: int, batch: int, tag: str) -> tuple[float, float, float]:
    """(submissions/s, worker CPU s per submission, share that fails a task) of the mixed workload, one
    worker per core, warm.  ``cores`` / CPU per submission is the rate on an otherwise idle machine."""
    with GradingPool(find_assignment("exercise4"), workers=cores) as pool:
        for f in [pool.submit(files) for _, files in mixed(4 * cores, f"{tag}-mixedwarm")]:
            f.result()  # every worker has compiled and rendered the references and catalogued mistakes
        submissions = mixed(batch, tag)
        pids = pool.worker_pids()
        cpu = cpu_seconds(pids)
        start = time.perf_counter()
        documents = [f.result() for f in [pool.submit(files) for _, files in submissions]]
        elapsed = time.perf_counter() - start
        cpu = cpu_seconds(pids) - cpu if pids == pool.worker_pids() else float("nan")
    assert all(d["status"] == "graded" for d in documents)
    failed = sum(_fails_a_task(d, case) for d, (case, _) in zip(documents, submissions, strict=True))
    return batch / elapsed, cpu / batch, failed / batch


def failing(tag: str) -> Files:
    """The example with a mistake in each program (reflect() sign, unnormalised half vector)."""
    out = []
    for name, data in variant(tag):
        text = data.decode()
        text = text.replace("reflect(-L, N)", "reflect(L, N)").replace("normalize(L + V)", "(L + V)")
        out.append((name, text.encode()))
    return out


def failing_vs_passing(runs: int, tag: str) -> tuple[float, float, float]:
    """Median seconds of a failing submission with and without hints, and of a passing one, in one warm
    process each (the mistake programs compiled and their renders cached, as in a worker)."""
    medians = []
    for kind, hints in (("failing", True), ("failing", False), ("passing", True)):
        grader = Grader(load_assignment(find_assignment("exercise4")), threads=1, hints=hints)
        grader.grade_files(variant(f"{tag}-pwarm-{hints}"))
        warm = grader.grade_files(failing(f"{tag}-fwarm-{hints}")).to_json()  # compiles the mistake programs
        assert any(t["hint"] for t in warm["tasks"]) == hints
        times = []
        for i in range(runs):
            files = failing(f"{tag}-f{hints}{i}") if kind == "failing" else variant(f"{tag}-p{i}")
            start = time.perf_counter()
            grader.grade_files(files)
            times.append(time.perf_counter() - start)
        grader.close()
        medians.append(statistics.median(times))
    return medians[0], medians[1], medians[2]


def cpu_seconds(pids: list[int]) -> float:
    """User + system CPU seconds the processes have used so far (Linux /proc)."""
    total = 0
    for pid in pids:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        total += int(fields[11]) + int(fields[12])  # utime, stime: fields 14 and 15 of proc(5)
    return total / os.sysconf("SC_CLK_TCK")


def pool_figures(cores: int, batch: int, latency_runs: int, tag: str) -> tuple[float, float, float, float]:
    """(throughput in submissions/s, p50 s, p95 s, worker CPU s per submission) with one worker per core."""
    with GradingPool(find_assignment("exercise4"), workers=cores) as pool:
        for f in [pool.submit(variant(f"{tag}-poolwarm-{i}")) for i in range(2 * cores)]:
            f.result()  # every worker has its reference renders cached, as in service
        submissions = [variant(f"{tag}-batch-{i}") for i in range(batch)]
        pids = pool.worker_pids()
        cpu = cpu_seconds(pids)
        start = time.perf_counter()
        documents = [f.result() for f in [pool.submit(files) for files in submissions]]
        elapsed = time.perf_counter() - start
        cpu = cpu_seconds(pids) - cpu if pids == pool.worker_pids() else float("nan")
        assert all(d["status"] == "graded" for d in documents)
        latencies = []
        for i in range(latency_runs):
            files = variant(f"{tag}-latency-{i}")
            start = time.perf_counter()
            pool.grade(files)
            latencies.append(time.perf_counter() - start)
    cuts = statistics.quantiles(latencies, n=20, method="inclusive")
    return batch / elapsed, statistics.median(latencies), cuts[18], cpu / batch


# What a user might script instead of the pool: a fresh interpreter per submission that creates its own
# GL context and grades in-process (no worker, no watchdog).
NAIVE_SCRIPT = """
import sys
from pathlib import Path
from grader.assignment import find_assignment, load_assignment
from grader.grade import Grader
grader = Grader(load_assignment(find_assignment("exercise4")), threads=1)
print(grader.grade_paths([Path(sys.argv[1])]).dumps())
"""


def naive(runs: int, tag: str) -> float:
    """Submissions per second of a loop that starts one fresh grading process per submission."""
    with tempfile.TemporaryDirectory() as tmp:
        folders = []
        for i in range(runs):
            folder = Path(tmp) / f"s{i}"
            folder.mkdir()
            for name, data in variant(f"{tag}-naive-{i}"):
                (folder / name).write_bytes(data)
            folders.append(folder)
        start = time.perf_counter()
        for folder in folders:
            proc = subprocess.run([sys.executable, "-c", NAIVE_SCRIPT, str(folder)],
                                  capture_output=True, cwd=ROOT, check=False)
            assert proc.returncode == 0 and b'"status": "graded"' in proc.stdout, proc.stderr.decode()
        return runs / (time.perf_counter() - start)


def print_mixed(cores: int, batch: int, rate: float, cpu_per: float, share: float) -> None:
    """The mixed workload's lines: the measured rate and the rate its CPU time allows on idle cores."""
    print(f"{f'pool, {cores} workers, 7 failing : 3 passing':<40} {rate:8.2f} submissions/s   "
          f"({batch} distinct corpus submissions, {100 * share:.0f}% fail a task)")
    print(f"{'  worker CPU per submission':<40} {cpu_per:8.3f} s   (idle {cores} cores: "
          f"{cores / cpu_per:.2f} submissions/s)")


def main() -> None:
    """Print every figure and the ratios on the last line."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=15, help="floor runs")
    parser.add_argument("--batch", type=int, default=50, help="submissions in the throughput batch")
    parser.add_argument("--latency", type=int, default=20, help="sequential submissions for p50/p95")
    parser.add_argument("--naive", type=int, default=50, help="fresh processes actually run")
    parser.add_argument("--students", type=int, default=100, help="students in the batch-CLI figure")
    parser.add_argument("--mixed-only", action="store_true", help="only the mixed workload's figure")
    args = parser.parse_args()
    cores = len(os.sched_getaffinity(0))
    tag = str(time.time_ns())
    if args.mixed_only:
        print(f"load average before the run: {os.getloadavg()[0]:.2f}")
        print_mixed(cores, args.batch, *mixed_figure(cores, args.batch, tag))
        return
    floor_s = floor(args.runs, tag)
    print(f"load average before the run: {os.getloadavg()[0]:.2f} (other work on this machine skews every figure)")
    throughput, p50, p95, cpu_per = pool_figures(cores, args.batch, args.latency, tag)
    mixed = mixed_figure(cores, args.batch, tag)
    naive_rate = naive(args.naive, tag)
    print(f"cores: {cores}   llvmpipe threads: 1 everywhere")
    print(f"{'floor ideal (cores / floor)':<40} {cores / floor_s:8.2f} submissions/s")
    print(f"{f'pool, {cores} workers, {args.batch} submissions':<40} {throughput:8.2f} submissions/s")
    print(f"{'  worker CPU per submission':<40} {cpu_per:8.3f} s   (floor {floor_s:.3f} s wall)")
    print_mixed(cores, args.batch, *mixed)
    print(f"{'pool latency on an idle pool':<40} p50 {p50:.3f} s   p95 {p95:.3f} s   ({args.latency} runs)")
    print(f"{'naive: one fresh process per submission':<40} {naive_rate:8.2f} submissions/s   "
          f"({args.naive} run sequentially; {args.batch} would take {args.batch / naive_rate:.1f} s)")
    fail_s, bare_s, pass_s = failing_vs_passing(args.runs, tag)
    print(f"{'failing submission (warm), with hints':<40} {fail_s:8.3f} s   (without hints {bare_s:.3f} s, "
          f"passing {pass_s:.3f} s)")
    cold, rerun, _, plain = batch_figures(args.students, tag)
    print(f"{f'batch, {cores} workers, {args.students} students':<40} {args.students / cold:8.2f} submissions/s   "
          f"(with feedback images; {args.students / plain:.2f}/s without; re-run from the cache {rerun:.2f} s)")
    print(f"pool_vs_floor={throughput / (cores / floor_s):.2f} pool_vs_naive={throughput / naive_rate:.1f} "
          f"hints_overhead={fail_s / bare_s:.2f} failing_vs_passing={fail_s / pass_s:.2f}")


if __name__ == "__main__":
    main()
