"""Whole runs: both backends bit-identical, results on disk, the failure path, the CLI, and every
scenario in scenarios/ that its FMUs allow."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from fmpy.util import read_csv

from fmus.registry import FMUS
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario

from support.build import ROOT
from support.scenarios import RAMP_INTO_GAIN, SCENARIOS, scenario_files

SHORT = {"plant_hover": ["stop_time=0.1"]}


@pytest.mark.parametrize("name, settings", [
    ("toy_loop", []), ("toy_loop", ["coupling=jacobi"]), ("toy_multirate", ["extrapolation=linear"]),
    ("toy_multirate", ["coupling=gauss-seidel"]), ("plant_hover", SHORT["plant_hover"] + ["record.interval=0.001"]),
    ("paper_nominal", ["stop_time=0.1", "record.interval=0.002"]), ("paper_disturbed", ["stop_time=0.1"]),
    ("multirate_default", ["stop_time=0.1"]),
])
def test_fmu_and_direct_backends_write_the_same_bytes(tmp_path, registered_fmus, name, settings):
    files = []
    for backend in ("fmu", "direct"):
        r = run_scenario(SCENARIOS / f"{name}.toml", tmp_path / backend, settings, backend, registered_fmus)
        assert r.status == "ok", r.error
        files.append(r.csv.read_bytes())
    assert files[0] == files[1] and files[0].count(b"\n") > 10
    for backend in ("fmu", "direct"):  # deterministic: run again, the same bytes (tests/reliability/test_reliability_determinism.py)
        again = run_scenario(SCENARIOS / f"{name}.toml", tmp_path / f"again_{backend}", settings, backend, registered_fmus)
        assert again.csv.read_bytes() == files[0]


def test_results_are_readable_and_described(tmp_path, registered_fmus):
    r = run_scenario(SCENARIOS / "plant_hover.toml", tmp_path / "hover", SHORT["plant_hover"], "fmu", registered_fmus)
    res = read_csv(r.csv)
    assert res.dtype.names[:2] == ("time", "plant.load.x[1]") and "plant.load.R[1;2]" in res.dtype.names
    assert res["time"][-1] == 0.1 and len(res) == 11
    np.testing.assert_allclose(res["plant.load.x[3]"], 1.0, atol=1e-9)  # a hover stays put
    pandas = pytest.importorskip("pandas")
    frame = pandas.read_csv(r.csv)
    assert list(frame.columns) == list(res.dtype.names)
    np.testing.assert_array_equal(frame["plant.cable[2].tension"].to_numpy(), res["plant.cable[2].tension"])
    summary = json.loads((r.folder / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["error"] is None and summary["backend"] == "fmu"
    assert set(summary["versions"]) >= {"python", "numpy", "fmpy", "pythonfmu", "git"}
    assert summary["metrics"]["instances"]["plant"] == {**summary["metrics"]["instances"]["plant"],
                                                        "model": "Plant", "step": 0.001, "steps": 100}
    assert summary["set"] == ["stop_time=0.1"] and r.timings["wall"] > 0 and r.timings["steps"]["plant"] > 0
    assert not {"wall_time", "started"} & set(summary)   # same inputs, same bytes


@pytest.mark.parametrize("backend", ["fmu", "direct"])
def test_a_failing_fmu_stops_the_run_cleanly(tmp_path, registered_fmus, fmi_calls, quadload, backend):
    out = tmp_path / "fault"
    rc, stdout, stderr = quadload("run", SCENARIOS / "toy_fault.toml", "--out", out, "--fmus", registered_fmus,
                                  "--backend", backend)
    assert rc == 1
    headline, details, recorded = stderr.strip().splitlines()  # what is wrong, then the record of it
    assert headline == "quadload: run failed: instance 'faulty' failed at t = 1.0 s: injected fault at t = 1.0"
    assert details.startswith("  details: instance 'faulty': fmi2DoStep ") and "at t = 1.0 s" in details
    assert recorded == f"  what was recorded is in {out}" and "Traceback" not in stderr
    res = read_csv(out / "results.csv")
    assert res["time"][-1] == 1.0 and len(res) == 11
    np.testing.assert_allclose(res["integrator.x"], res["time"], atol=1e-12)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "injected fault" in summary["error"]
    if backend == "fmu":
        assert sorted(fmi_calls.instantiated) == sorted(fmi_calls.freed) == ["faulty", "integrator"]


def test_an_input_that_makes_an_output_inf_stops_the_run_at_that_step(tmp_path, scenario_file, registered_fmus,
                                                                       fmi_calls):
    """The FMU refuses the step whose output would be inf (the master's own check of what an FMU
    publishes: tests/reliability/test_reliability_numerics.py, with an FMU that does publish it)."""
    path = scenario_file(RAMP_INTO_GAIN + """[[overrides]]
    variable = "gain.u"
    value = inf
    start_time = 0.5
    """)
    r = run_scenario(path, tmp_path / "nan", (), "fmu", registered_fmus)
    assert r.status == "failed" and r.error == (
        "instance 'gain': fmi2DoStep returned discard at t = 0.5 s: ToyGain.do_step(t=0.5, h=0.1) failed: "
        "NumericalError: ToyGain: output y is inf at t = 0.6")
    res = read_csv(r.csv)
    assert res["time"][-1] == 0.5 and np.all(np.isfinite(res["gain.y"]))
    assert len(fmi_calls.instantiated) == len(fmi_calls.freed) == 2


def test_overrides_hold_an_input_over_a_window(tmp_path, scenario_file):
    path = scenario_file("""
        stop_time = 1.0
        step = 0.1
        [instances.x]
        model = "ToyIntegrator"
        inputs = { u = 1.0 }
        [[overrides]]
        variable = "x.u"
        value = -1.0
        start_time = 0.3
        stop_time = 0.5
        [record]
        variables = ["x.u", "x.x"]
        """)
    r = run_scenario(path, tmp_path / "o", (), "direct")
    res = read_csv(r.csv)
    np.testing.assert_array_equal(res["x.u"][1:], [1, 1, 1, -1, -1, 1, 1, 1, 1, 1])
    np.testing.assert_allclose(res["x.x"][-1], 0.6, atol=1e-12)


def test_cli_commands(tmp_path, registered_fmus, quadload):
    for command in ([], ["run"], ["check"], ["plot"], ["info"]):
        rc, out, _ = quadload(*command, "--help")
        assert rc == 0 and "usage: quadload" in out
    out_dir = tmp_path / "loop"
    rc, out, err = quadload("run", SCENARIOS / "toy_loop.toml", "--out", out_dir, "--fmus", registered_fmus,
                            "--set", "gain.k=4", "--set", "stop_time=0.5")
    assert rc == 0 and f"{out_dir}: 51 samples to t = 0.5 s" in out and "[#" not in err  # no bar off a terminal
    res = read_csv(out_dir / "results.csv")
    np.testing.assert_allclose(res["gain.y"], 4 * res["gain.u"], atol=1e-15)
    rc, out, _ = quadload("plot", out_dir)
    assert rc == 0 and (out_dir / "results.png").stat().st_size > 1000
    rc, out, _ = quadload("info", registered_fmus / "ToyGain.fmu")
    assert rc == 0 and "direct feedthrough" in out and "enabled  Boolean" in out
    rc, out, _ = quadload("check", SCENARIOS / "toy_loop.toml", "--fmus", registered_fmus)
    assert rc == 0 and "order: integrator -> gain" in out
    rc, _, err = quadload("run", SCENARIOS / "toy_loop.toml", "--fmus", registered_fmus, "--set", "gain.kk=1")
    assert rc == 1 and err.strip() == ("quadload: error: --set: gain.kk=1: ToyGain has no variable 'kk' "
                                       "(did you mean k?)")


def test_cli_errors_are_one_line_without_traceback(tmp_path):
    r = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(tmp_path / "none.toml")], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 1 and r.stderr == f"quadload: error: {tmp_path / 'none.toml'}: no such scenario file\n"


def _runnable(path):
    models = {i.model for i in load_scenario(path).instances}
    missing = sorted(models - set(FMUS))
    return pytest.param(path, marks=pytest.mark.skip(reason=f"FMUs not registered yet: {', '.join(missing)}")) \
        if missing else path


@pytest.mark.parametrize("path", [_runnable(p) for p in scenario_files()], ids=lambda p: p.stem)
def test_every_scenario_runs_to_completion(tmp_path, registered_fmus, path):
    """Shortened to 1 s (a multiple of every step used; long enough to pass the initial transient of
    the paper cases, where an unstable rate choice diverged at 0.65 s), through the FMUs."""
    r = run_scenario(path, tmp_path / path.stem, ["stop_time=1.0"], "fmu", registered_fmus)
    assert r.status == "ok", r.error
    assert read_csv(r.csv)["time"][-1] == 1.0


def test_a_bad_parameter_fails_initialisation_and_frees_everything(tmp_path, registered_fmus, fmi_calls):
    r = run_scenario(SCENARIOS / "plant_hover.toml", tmp_path / "bad", ["plant.m_L=-1"], "fmu", registered_fmus)
    assert r.status == "failed"
    assert r.error.startswith("instance 'plant': fmi2ExitInitializationMode returned error at t = 0.0 s: ")
    assert "parameter 'm_L': must be a finite number > 0, got -1.0" in r.error
    assert fmi_calls.instantiated == fmi_calls.freed == ["plant"]


def test_progress_bar_shows_simulated_time_wall_time_and_eta():
    import io

    from orchestrator.app.progress import ProgressBar
    stream = io.StringIO()
    bar = ProgressBar(stream, every=0.0)
    bar.start([], [], 0.0, 2.0)
    bar.sample(1.0, [])
    bar.finish("ok")
    assert "] 1.000/2 s  wall " in stream.getvalue() and "ETA" in stream.getvalue()


def test_fmu_messages_reach_the_instance_that_sent_them(tmp_path, registered_fmus):
    """fmpy's logger proxy is process-global (it calls the latest instance's logger): with seven
    instances, a plant warning must still be the plant's, and a plant failure must carry its reason."""
    path = SCENARIOS / "paper_nominal.toml"
    r = run_scenario(path, tmp_path / "w", ["stop_time=0.1", "plant.init.cable[3].l=0.98"], "fmu", registered_fmus)
    assert r.status == "ok", r.error
    compressed = [w for w in r.summary["warnings"] if "in compression" in w]
    assert compressed and all(w.startswith("instance 'plant': Plant: cable ") for w in compressed)
    bad = run_scenario(path, tmp_path / "f", ["stop_time=0.1", "plant.init.load.Omega[1]=1e200"], "fmu",
                       registered_fmus)
    assert bad.status == "failed" and bad.error.startswith("instance 'plant'") and "non-finite" in bad.error
