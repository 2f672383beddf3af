"""Pool throughput against the floor and the naive baseline, side by side in one run.

Run: .venv/bin/python benchmarks/throughput.py [--runs 15] [--batch 50] [--latency 20] [--naive 10]

1. the floor: median seconds to grade the example in one warm process (threads=1), with its breakdown;
2. the pool (workers = cores): submissions per second for ``--batch`` distinct submissions submitted at
   once, and single-submission latency p50/p95 on an idle pool;
3. the naive baseline: a loop starting one fresh Python process per submission that creates its own GL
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
from pathlib import Path

from grader.assignment import find_assignment, load_assignment
from grader.grade import Grader
from grader.pool import GradingPool
from grader.timing import PHASES

sys.path.insert(0, str(Path(__file__).resolve().parent))
from batch_throughput import batch_figures  # noqa: E402  (a sibling script, not a package)

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "submission"
Files = list[tuple[str, bytes]]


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


def main() -> None:
    """Print every figure and the ratios on the last line."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=15, help="floor runs")
    parser.add_argument("--batch", type=int, default=50, help="submissions in the throughput batch")
    parser.add_argument("--latency", type=int, default=20, help="sequential submissions for p50/p95")
    parser.add_argument("--naive", type=int, default=50, help="fresh processes actually run")
    parser.add_argument("--students", type=int, default=100, help="students in the batch-CLI figure")
    args = parser.parse_args()
    cores = len(os.sched_getaffinity(0))
    tag = str(time.time_ns())
    floor_s = floor(args.runs, tag)
    print(f"load average before the run: {os.getloadavg()[0]:.2f} (other work on this machine skews every figure)")
    throughput, p50, p95, cpu_per = pool_figures(cores, args.batch, args.latency, tag)
    naive_rate = naive(args.naive, tag)
    print(f"cores: {cores}   llvmpipe threads: 1 everywhere")
    print(f"{'floor ideal (cores / floor)':<40} {cores / floor_s:8.2f} submissions/s")
    print(f"{f'pool, {cores} workers, {args.batch} submissions':<40} {throughput:8.2f} submissions/s")
    print(f"{'  worker CPU per submission':<40} {cpu_per:8.3f} s   (floor {floor_s:.3f} s wall)")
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
