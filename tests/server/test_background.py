"""``BackgroundLoop``: the one loop under the service's background threads (senders, sweeps, the dispatcher)."""

from __future__ import annotations

import threading

import pytest

from server.background import BackgroundLoop


def _wait(event: threading.Event, what: str) -> None:
    if not event.wait(30):
        raise RuntimeError(f"the loop did not {what} within 30 s")


def test_a_woken_loop_runs_a_pass_and_a_failing_pass_does_not_end_it(caplog: pytest.LogCaptureFixture) -> None:
    failed, passed = threading.Event(), threading.Event()
    calls: list[str] = []

    def work() -> None:
        calls.append(threading.current_thread().name)
        if not failed.is_set():
            failed.set()
            raise RuntimeError("a database hiccup")
        passed.set()

    loop = BackgroundLoop("shadergrade-test-loop", work, interval=3600)  # only a wake runs a pass here
    loop.start()
    loop.wake()
    _wait(failed, "run a first pass")
    loop.wake()
    _wait(passed, "run a pass after a failed one")
    loop.stop(30)
    assert not loop.alive and loop.stopping
    assert calls == ["shadergrade-test-loop"] * 2
    (record,) = [r for r in caplog.records if r.name == "shadergrade.background"]
    assert "shadergrade-test-loop: a pass failed" in record.getMessage() and record.exc_info is not None


def test_the_interval_alone_runs_passes_and_stop_ends_them() -> None:
    twice = threading.Event()
    count = [0]

    def work() -> None:
        count[0] += 1
        if count[0] == 2:
            twice.set()

    loop = BackgroundLoop("shadergrade-test-interval", work, interval=0.01)
    loop.start()
    _wait(twice, "run two passes on its interval")
    loop.stop(30)
    after = count[0]
    assert not loop.alive
    loop.wake()  # a stopped loop runs nothing more
    assert count[0] == after
