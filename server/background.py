"""The service's background threads: one loop that runs a pass when woken or every so often, until stopped."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

log = logging.getLogger("shadergrade.background")


class BackgroundLoop:
    """A daemon thread that calls ``work`` when woken (``wake``) or every ``interval`` seconds until ``stop``.

    A pass that raises is logged with its traceback and the loop carries on: the next pass tries again
    (a database or network hiccup must not end a sender for good).  ``work`` that drains a queue checks
    ``stopping`` between items so that ``stop`` is not kept waiting.
    """

    def __init__(self, name: str, work: Callable[[], None], interval: float) -> None:
        self.name = name
        self.work = work
        self.interval = interval  # seconds between passes when nothing wakes the loop
        self._wake = threading.Event()
        self._stopping = threading.Event()
        self.thread = threading.Thread(target=self._run, name=name, daemon=True)

    @property
    def alive(self) -> bool:
        """Whether the thread runs (the health check's "grading")."""
        return self.thread.is_alive()

    @property
    def stopping(self) -> bool:
        """Whether ``stop`` was called."""
        return self._stopping.is_set()

    def start(self) -> None:
        """Start the thread."""
        self.thread.start()

    def wake(self) -> None:
        """Run a pass now (or right after the one in progress)."""
        self._wake.set()

    def stop(self, timeout: float) -> None:
        """Stop after the pass in progress, waiting at most ``timeout`` seconds for it."""
        self._stopping.set()
        self._wake.set()
        if self.thread.is_alive():
            self.thread.join(timeout)

    def _run(self) -> None:
        while not self._stopping.is_set():
            self._wake.wait(self.interval)
            self._wake.clear()
            if self._stopping.is_set():
                return
            try:
                self.work()
            except Exception:  # logged; the next pass tries again
                log.exception("%s: a pass failed", self.name)
