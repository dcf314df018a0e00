"""Determinism: the same scenario gives byte-identical CSVs run after run, with both backends, and
in fresh processes with different hash seeds (set and dict orders, object addresses and the like
must not leak into results). The in-process repetition of every scenario kind is in
tests/orchestrator/test_orchestrator_run.py::test_fmu_and_direct_backends_write_the_same_bytes."""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys

import pytest

from orchestrator.run import run_scenario

from support.build import ROOT
from support.scenarios import SCENARIOS

CASES = {"plant_hover": ["stop_time=0.05", "record.interval=0.001", "plant.init.cable[2].l=1.001"],
         "toy_multirate": ["extrapolation=linear"]}


@pytest.mark.parametrize("name", CASES)
def test_fresh_processes_with_other_hash_seeds_write_the_same_bytes(tmp_path, registered_fmus, name):
    reference = run_scenario(SCENARIOS / f"{name}.toml", tmp_path / "here", CASES[name], "fmu", registered_fmus)
    assert reference.status == "ok"
    expected = hashlib.sha256(reference.csv.read_bytes()).hexdigest()
    for backend, seed in (("fmu", "1"), ("direct", "2"), ("fmu", "random")):
        out = tmp_path / f"{backend}_{seed}"
        args = [sys.executable, "-m", "orchestrator", "run", SCENARIOS / f"{name}.toml", "--fmus", registered_fmus,
                "--backend", backend, "--out", out] + [x for s in CASES[name] for x in ("--set", s)]
        r = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=120,
                           env={**os.environ, "PYTHONHASHSEED": seed})
        assert r.returncode == 0, r.stderr
        assert hashlib.sha256((out / "results.csv").read_bytes()).hexdigest() == expected, (backend, seed)
        if backend == "fmu":  # the summary too (but the figures the command adds): no clock, address or set order
            here, there = (json.loads((f / "summary.json").read_text()) for f in (reference.folder, out))
            assert {**there, "files": here["files"]} == here
