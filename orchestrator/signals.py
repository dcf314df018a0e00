"""The signals that end a command: SIGINT (Ctrl-C), SIGTERM (timeout, schedulers, container stops)
and SIGHUP (a closed terminal), all handled alike.

A run asks the master to stop at the next step boundary (`stop_requests`); other commands raise
`Interrupted` where they are (`interrupts`), so their locks and temporary files are cleaned up on
the way out. Either way the command exits with 128 + the signal's number, as a shell reports a
process the signal ended. A signal ignored when the process started (nohup, a background job)
stays ignored; handlers are installed in the main thread only (Python delivers signals there).
A second signal while a run is stopping ends it the way the signal would have without us.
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
    """Set by the first ending signal; the master polls it between base steps."""

    def __init__(self):
        self.signum: int | None = None

    def __call__(self) -> bool:
        return self.signum is not None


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
    """A StopRequest that the ending signals set, for the block."""
    request = StopRequest()
    previous = {s: signal.getsignal(s) for s in ENDING}

    def handler(signum, frame):
        if request.signum is None:
            request.signum = signum
            return
        signal.signal(signum, previous[signum])  # asked twice: stop waiting for the step boundary
        signal.raise_signal(signum)

    with _handling(handler):
        yield request


@contextlib.contextmanager
def interrupts():
    """For the block, every ending signal raises Interrupted (as Ctrl-C raises KeyboardInterrupt)."""
    def handler(signum, frame):
        raise Interrupted(signum)

    with _handling(handler):
        yield
