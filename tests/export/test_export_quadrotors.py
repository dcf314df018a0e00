"""The export for other numbers of quadrotors: FMU copies of the per-N models, OSP and SSP files
naming them, and libcosim running the OSP system for 6 quadrotors as our Jacobi master does."""
from __future__ import annotations

import zipfile
from xml.etree import ElementTree

import pytest

from fmus.registry import QUADROTOR_MODELS, model_name

from support.build import build_fmus
from support.export import differences, export_and_ours, report, theirs
from support.scenarios import SCENARIOS

TOL = 1e-9
N = 6


@pytest.fixture(scope="module")
def exported(registered_fmus, tmp_path_factory):
    """multirate_default for 6 quadrotors to 3 s: its export, and our Jacobi run of it."""
    needed = [model_name(base, N) for base in QUADROTOR_MODELS]
    missing = [m for m in needed if not (registered_fmus / f"{m}.fmu").is_file()]
    if missing:
        build_fmus(registered_fmus, missing)
    return export_and_ours(SCENARIOS / "multirate_default.toml", [f"quadrotors={N}", "stop_time=3"], registered_fmus,
                           tmp_path_factory.mktemp("export_n6"))


def test_the_export_holds_the_models_for_6_and_six_attitude_controllers(exported):
    export, _ = exported
    assert sorted(p.name for p in set(export.fmus.values())) == sorted(
        ["Reference.fmu", "Plant_n6.fmu", "LoadController_n6.fmu", "AttitudeController.fmu"])
    osp = ElementTree.parse(export.osp).getroot()
    names = [s.get("name") for s in osp.iter() if s.tag.endswith("Simulator")]
    assert names == ["ref", "plant", "ctrl", *(f"att{j}" for j in range(1, N + 1))]
    with zipfile.ZipFile(export.ssp) as z:
        assert {"resources/Plant_n6.fmu", "resources/LoadController_n6.fmu"} <= set(z.namelist())


def test_libcosim_runs_the_osp_system_as_our_jacobi_run_to_1e_9_over_3_s(exported):
    export, mine = exported
    d = differences(theirs(export.osp, export.structure), mine, export.structure)
    assert len(d) > 100 and any("cable[6]" in k for k in d)
    assert report(f"multirate_default, {N} quadrotors, to 3 s, OSP", d) < TOL
