#!/usr/bin/env bash
# Installs everything and runs the test suite. pytest's own exit code is kept:
# 5 (nothing collected) fails the run like any other failure.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/python -m pytest -q "$@"
