"""The service under a burst of submissions: ``/healthz`` and ``POST /api/v1/submissions`` latency.

Run: .venv/bin/python benchmarks/submit_load.py [--database sqlite|postgresql|both] [--submissions 300]
     [--threads 20] [--workers 2]

For each database a real uvicorn server runs in its own process (PostgreSQL: a schema of its own on
127.0.0.1:5432, database ``test``, dropped afterwards; SQLite: a file in a temporary directory), with the
rate limits off and the local grading pool grading as submissions arrive.  ``--threads`` clients post
``--submissions`` distinct multipart submissions (the example with a unique comment, each under its own
student) while one more client asks ``/healthz`` every 20 ms; the script prints p50/p99 of both during
the burst.  Targets: ``/healthz`` p99 < 100 ms, POST p99 < 250 ms.
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import sqlalchemy as sa

from server.auth import create_token
from server.db import make_engine, migrate, session_factory

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "submission"
POSTGRES = "postgresql://postgres@127.0.0.1:5432/test"
BOUNDARY = "shadergrade-load-boundary"
HEALTH_INTERVAL = 0.02  # seconds between two /healthz requests


def multipart(student: str, tag: str) -> bytes:
    """A multipart body: the student field and the example's files, each with a comment unique to ``tag``."""
    parts = [f'--{BOUNDARY}\r\nContent-Disposition: form-data; name="student"\r\n\r\n{student}\r\n'.encode()]
    for path in sorted(EXAMPLE.iterdir()):
        head = (f'--{BOUNDARY}\r\nContent-Disposition: form-data; name="files"; filename="{path.name}"\r\n'
                "Content-Type: application/octet-stream\r\n\r\n")
        parts.append(head.encode() + path.read_bytes() + f"\n// load {tag}\n\r\n".encode())
    return b"".join(parts) + f"--{BOUNDARY}--\r\n".encode()


def free_port() -> int:
    """A TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@contextmanager
def database(kind: str, data_dir: Path) -> Iterator[str]:
    """A fresh database URL of this kind, removed afterwards."""
    if kind == "sqlite":
        yield f"sqlite:///{data_dir / 'shadergrade.db'}"
        return
    schema = f"sg_load_{uuid.uuid4().hex[:10]}"
    admin = sa.create_engine(POSTGRES.replace("postgresql://", "postgresql+psycopg://"))
    with admin.begin() as c:
        c.execute(sa.text(f"CREATE SCHEMA {schema}"))
    try:
        yield f"{POSTGRES}?options=-csearch_path%3D{schema}"
    finally:
        with admin.begin() as c:
            c.execute(sa.text(f"DROP SCHEMA {schema} CASCADE"))
        admin.dispose()


def lms_token(url: str) -> str:
    """An lms token's secret, created in the (migrated) database."""
    engine = make_engine(url)
    migrate(engine)
    with session_factory(engine)() as session:
        _, secret = create_token(session, "load benchmark", "lms")
    engine.dispose()
    return secret


def cpu_seconds(pid: int) -> float:
    """User and system CPU seconds the process has used so far (Linux), its threads included."""
    fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime


@contextmanager
def server(url: str, data_dir: Path, workers: int) -> Iterator[tuple[int, int]]:
    """A uvicorn process serving the app on this database with the limits off; its port and pid."""
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SHADERGRADE_DATABASE_URL": url,
           "SHADERGRADE_DATA_DIR": str(data_dir), "SHADERGRADE_WORKERS": str(workers),
           "SHADERGRADE_RATE_PER_TOKEN": "0", "SHADERGRADE_RATE_PER_STUDENT": "0"}
    process = subprocess.Popen([sys.executable, "-m", "uvicorn", "--factory", "server.main:create_app",
                                "--host", "127.0.0.1", "--port", str(port), "--log-level", "warning"],
                               env=env, cwd=ROOT)  # cwd: `-m` imports the server from the working directory
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            try:
                if request(port, "GET", "/healthz")[0] == 200:
                    break
            except OSError:
                time.sleep(0.2)
        else:
            raise SystemExit("the server did not answer /healthz within 120 s")
        yield port, process.pid
    finally:
        process.terminate()
        process.wait(30)


def request(port: int, method: str, path: str, body: bytes | None = None,
            headers: dict[str, str] | None = None) -> tuple[int, float]:
    """One request on a fresh connection: its status and seconds until the whole answer was read."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
    start = time.perf_counter()
    try:
        connection.request(method, path, body=body, headers=headers or {})
        answer = connection.getresponse()
        answer.read()
        return answer.status, time.perf_counter() - start
    finally:
        connection.close()


def percentiles(seconds: list[float]) -> str:
    """p50 and p99 in milliseconds."""
    if len(seconds) < 2:
        return "too few samples"
    cuts = statistics.quantiles(seconds, n=100, method="inclusive")
    return f"p50 {statistics.median(seconds) * 1000:7.1f} ms   p99 {cuts[98] * 1000:7.1f} ms   (n={len(seconds)})"


def burst(port: int, secret: str, submissions: int, threads: int) -> tuple[list[float], list[float], list[int]]:
    """Post the submissions from ``threads`` clients while polling /healthz; (health, post) seconds, statuses."""
    headers = {"Authorization": f"Bearer {secret}", "Content-Type": f"multipart/form-data; boundary={BOUNDARY}"}
    bodies = [multipart(f"load-{i:04d}", uuid.uuid4().hex) for i in range(submissions)]
    posts: list[float] = []
    statuses: list[int] = []
    health: list[float] = []
    lock = threading.Lock()
    done = threading.Event()

    def client(index: int) -> None:
        for body in bodies[index::threads]:
            status, seconds = request(port, "POST", "/api/v1/submissions", body, headers)
            with lock:
                posts.append(seconds)
                statuses.append(status)

    def poll() -> None:
        while not done.is_set():
            status, seconds = request(port, "GET", "/healthz")
            health.append(seconds)
            done.wait(HEALTH_INTERVAL)

    poller = threading.Thread(target=poll)
    poller.start()
    clients = [threading.Thread(target=client, args=(i,)) for i in range(threads)]
    for t in clients:
        t.start()
    for t in clients:
        t.join()
    done.set()
    poller.join()
    return health, posts, statuses


def run(kind: str, submissions: int, threads: int, workers: int) -> None:
    """Measure one database and print the figures."""
    load = os.getloadavg()[0]  # the latencies mean little on a machine busy with other work
    with tempfile.TemporaryDirectory() as tmp, database(kind, Path(tmp)) as url:
        secret = lms_token(url)
        with server(url, Path(tmp), workers) as (port, pid):
            request(port, "GET", "/healthz")
            started, cpu = time.perf_counter(), cpu_seconds(pid)
            health, posts, statuses = burst(port, secret, submissions, threads)
            elapsed, cpu = time.perf_counter() - started, cpu_seconds(pid) - cpu
            connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
            connection.request("GET", "/healthz")
            depth = json.loads(connection.getresponse().read()).get("queue_depth")
            connection.close()
    accepted = sum(1 for s in statuses if s == 202)
    print(f"{kind}: {submissions} submissions from {threads} threads in {elapsed:.1f} s "
          f"({accepted} accepted; {depth} still queued after the burst)")
    print(f"  web process CPU {cpu:.2f} s ({cpu / submissions * 1000:.1f} ms a submission; the grading workers "
          "are other processes); load average before the burst "
          f"{load:.1f} on {os.cpu_count()} cores")
    print(f"  /healthz  {percentiles(health)}")
    print(f"  POST      {percentiles(posts)}")


def main() -> None:
    """Parse the arguments and measure each database."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--database", choices=("sqlite", "postgresql", "both"), default="both")
    parser.add_argument("--submissions", type=int, default=300)
    parser.add_argument("--threads", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2, help="grading pool processes of the server")
    args = parser.parse_args()
    for kind in ("postgresql", "sqlite") if args.database == "both" else (args.database,):
        run(kind, args.submissions, args.threads, args.workers)


if __name__ == "__main__":
    main()
