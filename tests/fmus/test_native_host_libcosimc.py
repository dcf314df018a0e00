"""libcosim's C library runs the exported multirate_default (native FMUs) in a C program of ours
(tests/hosts/cosim_run.c) with no Python in its process: an empty environment but LD_LIBRARY_PATH,
20 of 20 runs exit 0 with the same bytes, and the values match our own Jacobi run to 1e-9 over 3 s."""
from __future__ import annotations

import csv
import io
import time
from pathlib import Path

import libcosimpy
import numpy as np
import pytest

from orchestrator.export import export_scenario
from orchestrator.scenario import load_scenario

from support.native_hosts import HOSTS, bare, bare_env_for, cc, native, run_many
from support.export import differences, ours, report
from support.scenarios import SCENARIOS

LIBCOSIMC = Path(libcosimpy.__file__).parent / "libcosimc"
SCENARIO = SCENARIOS / "multirate_default.toml"
SETS = ["stop_time=3"]
RUNS = 20
TOL = 1e-9


@pytest.fixture(scope="module")
def fmus(native_fmus, tmp_path_factory) -> Path:
    """A folder with the native FMUs of the scenario's models (the export copies them)."""
    folder = tmp_path_factory.mktemp("multirate_fmus")
    for model in sorted({i.model for i in load_scenario(SCENARIO).instances}):
        (folder / f"{model}.fmu").symlink_to(native(native_fmus, model).fmu)
    return folder


@pytest.fixture(scope="module")
def exported(fmus, tmp_path_factory):
    return export_scenario(SCENARIO, tmp_path_factory.mktemp("multirate_export"), SETS, fmus)


@pytest.fixture(scope="module")
def program(tmp_path_factory) -> Path:
    return cc([HOSTS / "cosim_run.c"], tmp_path_factory.mktemp("cosim_run") / "cosim_run", f"-L{LIBCOSIMC}", "-lcosimc")


def command(program, export) -> list:
    sc, structure = export.structure.scenario, export.structure
    samples = (sc.stop - sc.start) // min(i.step for i in structure.instances) + 2
    return [program, export.osp, sc.start, sc.stop, sc.record_interval, samples,
            *(f"{i}.{v}" for i, v in structure.record)]


def read(text: str) -> dict[str, np.ndarray]:
    rows = list(csv.reader(io.StringIO(text)))
    data = np.array(rows[1:], dtype=float)
    return {name: data[:, k] for k, name in enumerate(rows[0])}


def test_libcosimc_program_runs_multirate_default_20_of_20_and_matches_jacobi(program, exported, fmus, tmp_path):
    cmd, env = command(program, exported), bare_env_for(LIBCOSIMC)
    started = time.perf_counter()
    runs = run_many(bare(cmd, env), RUNS)
    took = time.perf_counter() - started
    failed = [(code, err[-2000:]) for code, _, err in runs if code != 0]
    print(f"\ncosim_run (env -i, LD_LIBRARY_PATH={LIBCOSIMC}): {RUNS - len(failed)} of {RUNS} runs of 3 s of "
          f"multirate_default exit 0; {took:.1f} s for all")
    assert not failed, failed[:2]
    assert len({out for _, out, _ in runs}) == 1, "the runs differ"
    d = differences(read(runs[0][1]), ours(SCENARIO, SETS, fmus, tmp_path / "ours"), exported.structure)
    load = {k: v for k, v in d.items() if k.startswith("plant.load.")}
    report("multirate_default to 3 s, libcosimc C program, load only", load)
    assert report("multirate_default to 3 s, libcosimc C program", d) < TOL
