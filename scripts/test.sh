#!/usr/bin/env bash
# Installs everything, compiles the FMUs the suite runs into the build cache, and runs the test
# suite. pytest's own exit code is kept: 5 (nothing collected) fails the run like any other failure.
set -euo pipefail
cd "$(dirname "$0")/.."
# bytecode caches kept (a machine may switch them off): the suite starts some hundred Python processes
# (the command line, sweep and study workers, fresh-process checks, two pytest workers), and each would
# compile the project's modules, and pytest its test modules, again
unset PYTHONDONTWRITEBYTECODE
bash scripts/setup.sh
# compiling is set-up, as for the main job: a later run finds these in the cache (keyed by source). Every
# FMU carries the binaries of every platform whose cross compiler is installed; the sanitized binaries
# are those the hostile-input tests load
.venv/bin/python -m fmus.build --out build/fmus --quadrotors 3 5 6 7 8 --sanitized --platforms installed > /dev/null
exec .venv/bin/python -m pytest -q "$@"
