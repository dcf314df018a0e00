"""Ending a command-line process that has loaded FMU binaries, without pythonfmu's exit-time fault.

pythonfmu 0.7.0's binary frees an object of its own in a C++ exit handler and reads it afterwards in
its library destructor (`finalizePythonInterpreter`); valgrind shows the invalid read at exit of every
process that instantiated one of its FMUs. Whether that ends in an abort ("corrupted double-linked
list", exit status -6) depends on what reused the memory meanwhile: it came and went with unrelated
changes of this project (docs/reliability.md). The command-line entry points therefore end such a
process with os._exit after flushing everything: by then every result is written and every FMU freed.
Processes that loaded no FMU binary exit normally.
"""
from __future__ import annotations

import logging
import os
import sys
from typing import NoReturn


def fmu_binaries_loaded() -> bool:
    """Whether a shared library from an FMU's binaries/ folder is mapped into this process (Linux)."""
    try:
        with open("/proc/self/maps") as maps:
            return any("/binaries/linux" in line for line in maps)
    except OSError:
        return False


def leave(code: int) -> NoReturn:
    """sys.exit(code), or, after FMU binaries were loaded, flush and os._exit(code)."""
    if not fmu_binaries_loaded():
        sys.exit(code)
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def entry(main) -> NoReturn:
    """Run a command's main() and leave with its status."""
    leave(main())
