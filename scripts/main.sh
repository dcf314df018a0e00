#!/usr/bin/env bash
# Installs everything, builds every FMU into build/fmus and runs the main job.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python -m fmus.build --out build/fmus
.venv/bin/python -m orchestrator.demo --fmus build/fmus --out results/demo
