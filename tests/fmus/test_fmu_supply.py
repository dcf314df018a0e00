"""`quadload run` builds the FMUs a scenario needs when they are missing or stale, from the one
build cache (fmus/native_build.py cached_build), once per source hash even when several runs
start at once; the C sources travel in the installed package, so a fresh clone installed with
pip runs the paper case without a build step."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from fmus.archive import read_zip, write_zip

from support.build import ROOT

TOY = ROOT / "scenarios" / "toy_loop.toml"
PROCESSES = 3


@pytest.fixture
def counted_cc(tmp_path, monkeypatch):
    """An empty build cache and a C compiler that logs each call: (the log, the environment to run with)."""
    log, cc = tmp_path / "cc.log", tmp_path / "cc"
    real = shutil.which("cc") or shutil.which("gcc")
    cc.write_text(f'#!/bin/sh\necho "$@" >> "{log}"\nexec "{real}" "$@"\n')
    cc.chmod(0o755)
    env = {"CC": str(cc), "QUADLOAD_NATIVE_CACHE": str(tmp_path / "cache" / "native")}
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    return log, {**os.environ, **env}


def compiles(log: Path) -> int:
    return len(log.read_text().splitlines()) if log.exists() else 0


def notes(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("quadload: note: built")]


def toy_scenario(folder: Path) -> Path:
    """toy_loop in a folder of its own: its default fmu_dir is then folder/../build/fmus."""
    folder.mkdir(parents=True)
    return Path(shutil.copy(TOY, folder / TOY.name))


def test_one_compile_when_several_processes_ask_the_cache_at_once(counted_cc):
    log, env = counted_cc
    code = "from fmus.native_build import cached_build; print(cached_build('ToyGain'))"
    procs = [subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, env=env, stdout=subprocess.PIPE, text=True)
             for _ in range(PROCESSES)]
    paths = {p.communicate(timeout=120)[0].strip() for p in procs}
    assert all(p.returncode == 0 for p in procs) and len(paths) == 1
    assert compiles(log) == 1  # the others waited for it, then took its file
    built = Path(paths.pop())
    left = sorted(f.name for f in built.parent.iterdir())
    assert left == [built.name, built.name + ".lock"]  # no temporary file left


def test_run_builds_what_is_missing_or_stale_and_says_so_in_one_line(quadload, counted_cc, tmp_path):
    log, _ = counted_cc
    scenario = toy_scenario(tmp_path / "scenarios")
    fmus = (tmp_path / "build" / "fmus").resolve()
    rc, _, stderr = quadload("run", scenario, "--out", tmp_path / "r1")
    assert rc == 0, stderr
    assert notes(stderr) == [f"quadload: note: built 2 FMUs into {fmus} (ToyIntegrator, ToyGain missing)"]
    assert compiles(log) == 2
    rc, _, stderr = quadload("run", scenario, "--out", tmp_path / "r2")
    assert rc == 0 and notes(stderr) == [] and compiles(log) == 2  # present and current: nothing to say

    # ToyGain from other sources (its GUID hashes them): rebuilt from the cache, no compile
    entries = read_zip(fmus / "ToyGain.fmu")
    md = entries["modelDescription.xml"].decode()
    guid = md.split('guid="{')[1].split("}")[0]
    write_zip(fmus / "ToyGain.fmu", {**entries, "modelDescription.xml": md.replace(guid, "0" * 8 + guid[8:]).encode()})
    rc, _, stderr = quadload("run", scenario, "--out", tmp_path / "r3")
    assert rc == 0 and notes(stderr) == [f"quadload: note: built 1 FMU into {fmus} (ToyGain stale)"]
    assert read_zip(fmus / "ToyGain.fmu") == entries and compiles(log) == 2


def test_exported_copies_and_others_fmus_are_left_alone(quadload, counted_cc, tmp_path):
    """An exported copy has its own GUID (resources/guid.txt), which the binary accepts: not stale."""
    scenario = toy_scenario(tmp_path / "scenarios")
    fmus = (tmp_path / "build" / "fmus").resolve()
    assert quadload("run", scenario, "--out", tmp_path / "r1")[0] == 0
    entries = read_zip(fmus / "ToyIntegrator.fmu")
    md = entries["modelDescription.xml"].decode()
    guid = md.split('guid="{')[1].split("}")[0]
    copy_guid = "f" * 8 + guid[8:]
    write_zip(fmus / "ToyIntegrator.fmu", {**entries, "resources/guid.txt": f"{{{copy_guid}}}\n".encode(),
                                           "modelDescription.xml": md.replace(guid, copy_guid).encode()})
    copied = (fmus / "ToyIntegrator.fmu").read_bytes()
    rc, _, stderr = quadload("run", scenario, "--out", tmp_path / "r2")
    assert rc == 0 and notes(stderr) == [] and (fmus / "ToyIntegrator.fmu").read_bytes() == copied, stderr


def test_runs_started_together_on_an_empty_cache_all_run_and_compile_each_model_once(counted_cc, tmp_path):
    log, env = counted_cc
    scenario = toy_scenario(tmp_path / "scenarios")
    procs = [subprocess.Popen([sys.executable, "-m", "orchestrator", "run", str(scenario), "--out",
                               str(tmp_path / f"r{k}")], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for k in range(PROCESSES)]
    said = [p.communicate(timeout=180) for p in procs]
    assert [p.returncode for p in procs] == [0] * PROCESSES, said
    assert compiles(log) == 2
    fmus = tmp_path / "build" / "fmus"
    cache = Path(env["QUADLOAD_NATIVE_CACHE"]).parent / "fmus"
    for model in ("ToyIntegrator", "ToyGain"):
        [cached] = cache.glob(f"{model}_*.fmu")
        assert (fmus / f"{model}.fmu").read_bytes() == cached.read_bytes()
    assert sorted(f.name for f in fmus.iterdir()) == ["ToyGain.fmu", "ToyIntegrator.fmu"]  # no temporary left


def test_the_installed_package_carries_every_c_source_a_build_reads(tmp_path):
    """The wheel `pip install .` installs: every .c and .h under components/native and fmus/native, and
    the master's C loop."""
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(ROOT), "-w", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    [wheel] = tmp_path.glob("quadload-*.whl")
    with zipfile.ZipFile(wheel) as z:
        packed = {n for n in z.namelist() if n.endswith((".c", ".h"))}
    sources = {str(p.relative_to(ROOT)) for folder in ("components/native", "fmus/native")
               for p in (ROOT / folder).rglob("*") if p.suffix in (".c", ".h")} | {"orchestrator/stepper.c"}
    assert sources and packed == sources


@pytest.mark.slow
def test_a_fresh_clone_installed_with_pip_runs_the_paper_case(tmp_path):
    """git clone, a new venv, `pip install .`, then `quadload run scenarios/paper_nominal.toml` in the
    clone, with an empty build cache: the FMUs come from the installed package's C sources. Slow
    (about 30 s measured, most of it pip installing numpy, matplotlib and FMPy from wheels)."""
    clone, venv = tmp_path / "clone", tmp_path / "venv"
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True, timeout=120)
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    pip = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "."], cwd=clone, capture_output=True,
                         text=True, timeout=1200)
    assert pip.returncode == 0, pip.stderr
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["QUADLOAD_NATIVE_CACHE"] = str(tmp_path / "cache" / "native")
    where = subprocess.run([str(venv / "bin" / "python"), "-c", "import fmus, components; print(fmus.__file__)"],
                           cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert str(venv) in where.stdout  # the installed package, not the clone's tree
    r = subprocess.run([str(venv / "bin" / "quadload"), "run", "scenarios/paper_nominal.toml"], cwd=clone, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    built = (f"quadload: note: built 4 FMUs into {clone / 'build' / 'fmus'} (Reference, Plant, LoadController, "
             "AttitudeController missing)")
    assert built in r.stderr.splitlines()
    assert "samples to t = 40.0 s" in r.stdout and "reference: paper, Section VII (nominal)" in r.stdout
