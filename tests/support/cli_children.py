"""The quadload command line in child processes, quickly: one server process imports the CLI once
(multiprocessing's forkserver) and forks a child per command, so a test can start many runs, race
them and signal them. Each child is the real CLI (orchestrator.app.cli.main, left through
orchestrator.leave as the console script leaves) in a process of its own, with stdout and stderr in
files and the signal dispositions of a process started from a terminal; optionally under a file-size
limit (RLIMIT_FSIZE, with SIGXFSZ ignored so that a write past it fails with EFBIG), or waiting for
a start signal shared with other children."""
from __future__ import annotations

import multiprocessing
import os
import resource
import signal
import sys
from dataclasses import dataclass
from pathlib import Path

CONTEXT = multiprocessing.get_context("forkserver")
CONTEXT.set_forkserver_preload(["support.cli_children", "orchestrator.app.cli", "orchestrator.run",
                                "orchestrator.app.figures", "orchestrator.app.plot", "orchestrator.backends.direct",
                                "matplotlib.pyplot"])


def _redirect(fd: int, path: Path) -> None:
    target = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(target, fd)
    os.close(target)


def _child(argv, cwd, stdout, stderr, fsize, go) -> None:
    signal.signal(signal.SIGINT, signal.default_int_handler)
    for s in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_DFL)
    _redirect(1, stdout)
    _redirect(2, stderr)
    sys.stdout = open(1, "w", closefd=False)
    sys.stderr = open(2, "w", closefd=False)
    os.chdir(cwd)
    if fsize is not None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
    if go is not None:
        go.wait(60)
    from orchestrator.app.cli import main
    from orchestrator.leave import leave
    leave(main([str(a) for a in argv]))


def _hold(folder, held, release) -> None:
    from orchestrator.lock import folder_lock
    with folder_lock(Path(folder), "run"):
        held.set()
        release.wait(60)


@dataclass
class Child:
    process: multiprocessing.Process
    stdout: Path
    stderr: Path

    @property
    def pid(self) -> int:
        return self.process.pid

    def signal(self, signum: int) -> None:
        os.kill(self.pid, signum)

    def wait(self, timeout: float = 60) -> int:
        """The exit status (negative: the signal that ended it)."""
        self.process.join(timeout)
        assert self.process.exitcode is not None, f"child {self.pid} still running after {timeout} s"
        return self.process.exitcode

    def err(self) -> str:
        return self.stderr.read_text()

    def out(self) -> str:
        return self.stdout.read_text()


def quadload(*argv, logs: Path, cwd: Path | None = None, fsize: int | None = None, go=None) -> Child:
    """Start `quadload ARGV...` in a child; its output goes to logs.out and logs.err."""
    logs.parent.mkdir(parents=True, exist_ok=True)
    out, err = logs.with_suffix(".out"), logs.with_suffix(".err")
    p = CONTEXT.Process(target=_child, args=(list(argv), str(cwd or Path.cwd()), out, err, fsize, go), daemon=True)
    p.start()
    return Child(p, out, err)


def start_event():
    return CONTEXT.Event()


def hold_lock(folder: Path):
    """A child holding `folder`'s lock: (process, release event), once it holds it."""
    held, release = CONTEXT.Event(), CONTEXT.Event()
    p = CONTEXT.Process(target=_hold, args=(str(folder), held, release), daemon=True)
    p.start()
    assert held.wait(60), "the child did not take the lock"
    return p, release
