"""The command line in process for the animation, report and browser tests, and the length of
their run of the paper's nominal case."""
from __future__ import annotations

import contextlib
import io

PAPER_SECONDS = 5.0


def cli(*argv) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `quadload ARGV` run in this process."""
    from orchestrator.app.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()
