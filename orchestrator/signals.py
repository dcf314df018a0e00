"""The signals that end a command: SIGINT (Ctrl-C), SIGTERM (timeout, schedulers, container stops)
and SIGHUP (a closed terminal), all handled alike.

While a run steps, a signal asks the master to stop at the next base step boundary (the request
is `deferred`); anywhere else (loading, building, writing figures, other commands) it raises
`Interrupted` where the program is, so that locks and temporary files are cleaned up on the way
out, and so does a second signal while a run is stopping. Either way the command exits with 128 +
the signal's number, as a shell reports a process the signal ended. A signal ignored when the
process started (nohup, a background job) stays ignored; handlers are installed in the main
thread only (Python delivers signals there).
"""
from __future__ import annotations

import contextlib
import signal
import threading

ENDING = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A command ended by a signal; KeyboardInterrupt's subclass, so Ctrl-C's clean-ups apply to all three."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(name(signum))


def name(signum: int) -> str:
    return signal.Signals(signum).name


def exit_status(signum: int) -> int:
    return 128 + signum


class StopRequest:
    """Set by an ending signal that comes while deferred; the master polls it between base steps."""

    def __init__(self):
        self.signum: int | None = None
        self.deferring = False

    def __call__(self) -> bool:
        return self.signum is not None

    @contextlib.contextmanager
    def deferred(self):
        """For the block, the first ending signal only sets the request."""
        self.deferring = True
        try:
            yield self
        finally:
            self.deferring = False


@contextlib.contextmanager
def _handling(handler):
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in ENDING}
    caught = [s for s in ENDING if previous[s] is not signal.SIG_IGN]
    for s in caught:
        signal.signal(s, handler)
    try:
        yield
    finally:
        for s in caught:
            signal.signal(s, previous[s])


@contextlib.contextmanager
def stop_requests():
    """For the block, the ending signals raise Interrupted, or, while the StopRequest yielded is
    deferred, set it (once: a second one raises)."""
    request = StopRequest()

    def handler(signum, frame):
        if not request.deferring or request.signum is not None:
            raise Interrupted(signum)
        request.signum = signum

    with _handling(handler):
        yield request


@contextlib.contextmanager
def interrupts():
    """For the block, every ending signal raises Interrupted (as Ctrl-C raises KeyboardInterrupt)."""
    with stop_requests():
        yield
