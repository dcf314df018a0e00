"""A layout declared once: a variable added to a copy of an interface needs no other edit.

The attitude controller's interface gets one more parameter in front of all the others, so every
value reference and every slot of the generated layout (fmus/layout.py) moves. Registered as a
model of its own on the same C model, it builds natively and runs paper_nominal in place of the
attitude controllers; the results must be the same bytes as with the original, since no line of
C or Python names a slot by its number.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from components.control.attitude import AttitudeController
from components.interface import Variable
from fmus import registry
from orchestrator.run import run_scenario

ROOT = Path(__file__).resolve().parents[2]
SPARE = Variable("spare", "parameter", 1.5, "", "a parameter that no code reads")


class WideAttitudeController(AttitudeController):
    interface = replace(AttitudeController.interface, variables=(SPARE, *AttitudeController.interface.variables))


@pytest.fixture
def wide_model(request):
    original = registry.entry("AttitudeController")
    registry.register("WideAttitude", "test_interface_copy:WideAttitudeController", dict(original.kwargs),
                      original.native)
    request.addfinalizer(lambda: registry.unregister("WideAttitude"))
    return "WideAttitude"


@pytest.mark.parametrize("backend", ["direct", "fmu"])
def test_a_variable_added_to_a_copy_of_an_interface_builds_and_runs_unchanged(tmp_path, wide_model, backend):
    text = (ROOT / "scenarios" / "paper_nominal.toml").read_text()
    assert text.count('model = "AttitudeController"') == 1
    wide = tmp_path / "wide.toml"
    wide.write_text(text.replace('model = "AttitudeController"', f'model = "{wide_model}"')
                    + f'\n[fmus]\n{wide_model} = "{tmp_path / "fmus" / (wide_model + ".fmu")}"\n' * (backend == "fmu"))
    if backend == "fmu":
        from fmpy import read_model_description

        from fmus.native_build import build_native, cached_build
        refs = [{v.name: v.valueReference for v in read_model_description(str(path)).modelVariables}
                for path in (cached_build("AttitudeController"), build_native(wide_model, tmp_path / "fmus"))]
        moved = [name for name, vr in refs[0].items() if refs[1][name] != vr]
        assert len(moved) == len(refs[0]) and "spare" in refs[1]   # every slot moved
    sets = ["stop_time=0.2", "att.spare=2.5"]   # set, and ignored by the C model
    runs = [run_scenario(path, tmp_path / path.stem, sets[:1] if path.stem == "paper_nominal" else sets, backend)
            for path in (ROOT / "scenarios" / "paper_nominal.toml", wide)]
    assert [r.status for r in runs] == ["ok", "ok"], [r.error for r in runs]
    assert runs[1].csv.read_bytes() == runs[0].csv.read_bytes()
    assert runs[1].summary["start_values"]["att1"]["spare"] == 2.5
