"""Writes the golden files of tests/golden/ from the numpy reference and the formulations' DOP853 oracle,
on purpose only: run it after a change to their numbers that the tests' live runs (-m slow) have confirmed.

    .venv/bin/python tests/golden/regenerate.py

The files hold what the default suite compares the C models with instead of running the numpy
reference each time; the slow suite runs the reference again and checks the files against it."""
from __future__ import annotations

import json
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(TESTS.parent), str(TESTS)]  # this checkout's packages and the tests' modules

from support.formulations import GOLDEN as FORMULATIONS_GOLDEN, write_golden as write_formulations
from support.undamped import UNDAMPED_GOLDEN, UNDAMPED_SEEDS, undamped_runs


def undamped_slack() -> None:
    runs = {}
    for seed in UNDAMPED_SEEDS:
        ref, moved = undamped_runs(seed)
        runs[str(seed)] = {"reference": ref.tolist(), "moved": moved.tolist()}
    UNDAMPED_GOLDEN.write_text(json.dumps(runs, indent=1) + "\n")  # repr floats: read back bit for bit
    print(f"wrote {UNDAMPED_GOLDEN.relative_to(TESTS.parent)}")


def formulations() -> None:
    write_formulations()
    print(f"wrote {FORMULATIONS_GOLDEN.relative_to(TESTS.parent)}")


if __name__ == "__main__":
    undamped_slack()
    formulations()
