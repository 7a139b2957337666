"""Interrupting a run (SIGINT, SIGTERM): it stops at the end of the physics step under way and
ends like any other run, with reason ``"interrupted"``.

:func:`stop_on_signals` turns the first SIGINT or SIGTERM into a :class:`StopRequest` that the
termination rule reads at the end of every step (:mod:`slam_uav.mission.termination`), so the
episode finishes on a whole step: the results are built, the outputs written (each file
atomically) and the recording closed, as for a timeout. Ending between steps, not wherever the
signal lands, keeps every part consistent (an estimator half-way through a scan, a trajectory
log half-appended cannot be evaluated). A second signal raises :class:`KeyboardInterrupt` at
once: the run is abandoned and nothing more is written (a hung finish can still be broken).

Only the command line installs the handlers (``slam-uav run``); library callers (a sweep's
workers, the Gymnasium environments, scenario scripts) keep Python's own behaviour.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

INTERRUPTED = "interrupted"
"""The ``reason`` of a run stopped by a signal."""

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Whether a stop was asked for, and by which signal (:attr:`signum`, None: not yet)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def request(self, signum: int) -> None:
        """Ask the run to stop after its current step (``signum``: the signal that asked)."""
        if self.signum is None:
            self.signum = int(signum)

    @property
    def exit_code(self) -> int:
        """The shell's code of a process ended by the signal: 128 + its number (130, 143)."""
        return 128 + (self.signum or 0)


@contextlib.contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """While open, the first SIGINT or SIGTERM sets the yielded :class:`StopRequest`; another
    one raises :class:`KeyboardInterrupt`. The previous handlers come back on exit. Outside
    the main thread (where Python allows no handler) nothing is installed and the request
    never fires."""
    stop = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handle(signum: int, _frame) -> None:
        if stop.requested:
            raise KeyboardInterrupt
        stop.request(signum)

    previous = {s: signal.signal(s, handle) for s in SIGNALS}
    try:
        yield stop
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
