"""The signals that end a command: SIGINT (Ctrl-C), SIGTERM (timeout, schedulers, container stops)
and SIGHUP (a closed terminal), all handled alike.

While a run steps, a signal asks the master to stop at the next base step boundary (the request
is `deferred`); anywhere else (loading, building, writing figures, other commands) it raises
`Interrupted` where the program is, so that locks and temporary files are cleaned up on the way
out, and so does a second signal while a run is stopping. Either way the command exits with 128 +
the signal's number, as a shell reports a process the signal ended. A signal ignored when the
process started (nohup, a background job) stays ignored; handlers are installed in the main
thread only (Python delivers signals there).

C code (an FMI call, the master's C loop) cannot take an exception, and Python runs a handler at
the first Python code it reaches, which may be a callback the C code calls (the FMU's logger):
an exception raised there is printed and dropped by ctypes, and the signal is lost. So while C code
runs (`hold` .. `release`, or `held()`), the handler only records the signal, and the caller acts
on it when the C code has returned (`act`). The hold is taken by the caller, not by the callback:
Python may run the handler on entering the callback, before any line of it.
"""
from __future__ import annotations

import contextlib
import signal
import threading

ENDING = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class _Holds(threading.local):
    depth = 0                  # holds open in this thread
    signum: int | None = None  # the first ending signal that came during them


_holds = _Holds()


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


def hold() -> None:
    """From now until release(), an ending signal is recorded rather than raised: C code runs."""
    _holds.depth += 1


def release() -> int | None:
    """End the latest hold; on ending the outermost one, the signal recorded during it (taken), else None."""
    _holds.depth -= 1
    return taken() if _holds.depth == 0 else None


def taken() -> int | None:
    """The signal recorded so far, which the caller now acts upon (it is recorded no more)."""
    signum, _holds.signum = _holds.signum, None
    return signum


def record(signum: int) -> None:
    """Record an ending signal that came where it cannot be raised (the first one counts)."""
    if _holds.signum is None:
        _holds.signum = signum


def act(signum: int | None) -> None:
    """Raise Interrupted for a signal that release() gave."""
    if signum is not None:
        raise Interrupted(signum)


@contextlib.contextmanager
def held():
    """For the block, ending signals are recorded; one that came is raised as the block ends (unless
    the block raised already)."""
    hold()
    try:
        yield
    finally:
        signum = release()
    act(signum)


def _handle(signum: int, request: StopRequest | None) -> None:
    if request is not None and request.deferring and request.signum is None:
        request.signum = signum
    elif _holds.depth:
        record(signum)
    else:
        raise Interrupted(signum)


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
    deferred, set it (once: a second one raises), or while C code runs, are recorded (hold)."""
    request = StopRequest()
    with _handling(lambda signum, frame: _handle(signum, request)):
        yield request


@contextlib.contextmanager
def interrupts():
    """For the block, every ending signal raises Interrupted (as Ctrl-C raises KeyboardInterrupt)."""
    with stop_requests():
        yield
