#!/usr/bin/env bash
# Installs everything, builds every FMU into build/fmus (for every platform it can), and runs the main job: the paper's
# nominal scenario end to end through the FMUs, printing its MSE per axis beside the paper's, then
# writes results/paper_nominal/report.html (figures, animation, provenance) and prints its path.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# every FMU with binaries for this machine and every platform whose cross compiler is installed
.venv/bin/python -m fmus.build --out build/fmus --platforms installed
.venv/bin/quadload run scenarios/paper_nominal.toml --out results/paper_nominal --report
