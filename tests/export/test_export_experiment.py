"""An export carries the scenario's experiment: each FMU copy's DefaultExperiment is the scenario's start and
stop time and its instances' communication step, so a tool that runs the copy alone runs it as the scenario;
and a scenario that libcosim will couple otherwise than written is tried so first."""
from __future__ import annotations

from fmpy import read_model_description, simulate_fmu

from orchestrator.export import export_scenario
from orchestrator.run import run_scenario
from orchestrator.timebase import to_seconds

from support.scenarios import SCENARIOS


def test_each_copy_of_multirate_default_runs_the_scenarios_times(registered_fmus, tmp_path):  # noqa: F811
    export = export_scenario(SCENARIOS / "multirate_default.toml", tmp_path / "export", [], registered_fmus)
    sc = export.structure.scenario
    assert (to_seconds(sc.start), to_seconds(sc.stop)) == (0.0, 40.0)
    steps = {}
    for inst in export.structure.instances:
        default = read_model_description(str(export.fmus[inst.name])).defaultExperiment
        assert (default.startTime, default.stopTime) == ("0.0", "40.0"), inst.name
        assert float(default.stepSize) == to_seconds(inst.step), inst.name
        steps[inst.name] = float(default.stepSize)
    assert steps["ctrl"] == 0.005 and steps["plant"] == steps["ref"] == steps["att1"] == 0.001
    # the built FMUs say otherwise: each model's own default (the Plant stops at 5 s, the controller steps 1 ms)
    built = {m: read_model_description(str(registered_fmus / f"{m}.fmu")).defaultExperiment
             for m in ("Plant", "LoadController")}
    assert built["Plant"].stopTime == "5.0" and built["LoadController"].stepSize == "0.001"
    # FMPy run on a copy alone follows it: the Plant's 40 s
    result = simulate_fmu(str(export.fmus["plant"]), output=["load.x[3]"])
    assert result["time"][-1] == 40.0


def test_exporting_a_gauss_seidel_scenario_says_whether_its_first_second_stays_finite_under_jacobi(
        registered_fmus, tmp_path):  # noqa: F811
    """libcosim couples Jacobi. The circle scenario (Gauss-Seidel, stable so) goes non-finite at 0.11 s coupled
    Jacobi, which the export's warning says, as a Jacobi run of ours does; multirate_default stays finite."""
    said = {}
    for name in ("circle_disturbed", "multirate_default"):
        export = export_scenario(SCENARIOS / f"{name}.toml", tmp_path / name, [], registered_fmus)
        (said[name],) = [w for w in export.warnings if "couples gauss-seidel" in w]
    jacobi = run_scenario(SCENARIOS / "circle_disturbed.toml", tmp_path / "jacobi", ["coupling=\"jacobi\"", "stop_time=1"],
                          "direct")
    assert jacobi.status == "failed" and jacobi.headline.startswith("instance 'plant' failed at t = 0.11 s")
    assert said["circle_disturbed"].endswith(": its first 1 s coupled Jacobi here (the native models) do not stay "
                                             f"finite: {jacobi.headline}")
    assert said["multirate_default"].endswith(": its first 1 s coupled Jacobi here (the native models) stay finite")
