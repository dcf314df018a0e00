"""The scenario key `quadrotors = N` and per-quadrotor instances (orchestrator/quadrotors.py): which
models and instances a scenario gets for N, how settings reach the copies, what is refused and how
the errors name file, key and range. Checked on the direct backend (no FMU files needed)."""
from __future__ import annotations

import tomllib

import pytest

from orchestrator.errors import ScenarioError
from orchestrator.run import check_scenario
from orchestrator.scenario import load_scenario

from support.scenarios import SCENARIOS, scenario_files

PAPER = SCENARIOS / "paper_nominal.toml"
RANGE = "must be a whole number from 3 to 8 (default 4)"


def models(sc) -> dict[str, str]:
    return {i.name: i.model for i in sc.instances}


def test_the_default_is_four_quadrotors_on_the_plain_models():
    sc = load_scenario(PAPER)
    assert sc.quadrotors == 4
    assert models(sc) == {"ref": "Reference", "plant": "Plant", "ctrl": "LoadController",
                          **{f"att{j}": "AttitudeController" for j in range(1, 5)}}
    assert [i.index for i in sc.instances if i.name.startswith("att")] == [1, 2, 3, 4]


@pytest.mark.parametrize("n", [3, 6, 8])
def test_n_quadrotors_give_the_models_for_n_and_n_attitude_controllers(n):
    sc = load_scenario(PAPER, [f"quadrotors={n}", "instances.plant.model=PlantReduced"])
    assert sc.quadrotors == n
    assert models(sc) == {"ref": "Reference", "plant": f"PlantReduced_n{n}", "ctrl": f"LoadController_n{n}",
                          **{f"att{j}": "AttitudeController" for j in range(1, n + 1)}}
    assert [(i.name, i.index) for i in sc.instances][3:] == [(f"att{j}", j) for j in range(1, n + 1)]


def test_every_copy_is_connected_to_its_quadrotor_by_the_naming_rule():
    st = check_scenario(PAPER, ["quadrotors=6"], backend="direct")
    fed = {(c.target, c.input): (c.source, c.output, c.origin) for c in st.connections}
    for j in range(1, 7):
        assert fed[(f"att{j}", "quad.R[2,3]")] == ("plant", f"quad[{j}].R[2,3]", "default rule")
        assert fed[(f"att{j}", "u[3]")] == ("ctrl", f"ctrl.u[{j},3]", "default rule")
        assert fed[("plant", f"quad[{j}].f")] == (f"att{j}", "quad.f", "default rule")
    assert not [c for c in st.connections if "[7]" in c.output or "[7," in c.output]
    assert st.order[:3] == ("ref", "plant", "ctrl") and st.order[3:] == tuple(f"att{j}" for j in range(1, 7))


@pytest.mark.parametrize("text, value", [("2", 2), ("9", 9), ("0", 0), ("-4", -4), ("6.0", 6.0), ("true", True),
                                         ('"6"', "6")])
def test_a_number_outside_3_to_8_is_refused_naming_the_range(text, value):
    with pytest.raises(ScenarioError) as e:
        load_scenario(PAPER, [f"quadrotors={text}"])
    assert str(e.value) == f"--set: quadrotors: {RANGE}, got {value!r}"


def test_in_the_file_the_error_names_the_file(scenario_file):
    path = scenario_file(PAPER.read_text().replace("stop_time = 40.0", "stop_time = 40.0\nquadrotors = 9"))
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(e.value) == f"{path}: quadrotors: {RANGE}, got 9"


def test_settings_reach_every_copy_one_copy_or_a_pattern():
    sc = load_scenario(PAPER, ["quadrotors=5", "att.eps=0.1", "att3.eps=0.2", "instances.att.step=0.004",
                               "instances.att5.step=0.008"])
    eps = {i.name: [s.value for s in i.settings if s.name == "eps"] for i in sc.instances if i.name.startswith("att")}
    assert eps == {"att1": [0.1], "att2": [0.1], "att3": [0.1, 0.2], "att4": [0.1], "att5": [0.1]}
    assert [sc.instance(f"att{j}").step for j in range(1, 6)] == [4_000_000] * 4 + [8_000_000]
    sc = load_scenario(PAPER, ["quadrotors=3", "att*.eps=0.3"])
    assert [s.value for j in (1, 2, 3) for s in sc.instance(f"att{j}").settings if s.name == "eps"] == [0.3] * 3


def test_a_copys_file_settings_are_named_by_its_declaration(scenario_file):
    text = PAPER.read_text().replace("per_quadrotor = true", "per_quadrotor = true\nparameters = { epz = 1.0 }")
    path = scenario_file(text)
    with pytest.raises(ScenarioError) as e:
        check_scenario(path, ["quadrotors=3"], backend="direct")
    assert str(e.value).startswith(f"{path}: instances.att.parameters.epz: AttitudeController has no variable 'epz'")


@pytest.mark.parametrize("declaration, key, says", [
    ("per_quadrotor = true\nindex = 2", "instances.att.index",
     "is given by per_quadrotor = true: copy j has index = j"),
    ("per_quadrotor = 1", "instances.att.per_quadrotor", "must be true or false, got 1"),
    ("per_quadrotor = true\n[instances.att2]\nmodel = \"AttitudeController\"", "instances.att",
     "per_quadrotor = true names its copies att1 .. att4, but [instances.att2] is declared too"),
])
def test_bad_per_quadrotor_declarations_are_refused(scenario_file, declaration, key, says):
    path = scenario_file(PAPER.read_text().replace("per_quadrotor = true", declaration))
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{path}: {key}: {says}"), str(e.value)


def test_per_quadrotor_cannot_come_from_the_command_line():
    with pytest.raises(ScenarioError, match=r"^--set: instances\.ref\.per_quadrotor: which instances exist is "
                                            r"decided before any --set setting"):
        load_scenario(PAPER, ["instances.ref.per_quadrotor=true"])


def test_per_quadrotor_false_is_one_ordinary_instance(scenario_file):
    path = scenario_file(PAPER.read_text().replace("per_quadrotor = true", "per_quadrotor = false\nindex = 1"))
    unfed = r"instances\.plant: inputs with no source and no start value: quad\[2\]\.f"
    with pytest.raises(ScenarioError, match=unfed):
        check_scenario(path, backend="direct")
    assert [i.name for i in load_scenario(path).instances] == ["ref", "plant", "ctrl", "att"]


def test_a_model_for_another_number_is_refused_naming_the_key(scenario_file):
    path = scenario_file(PAPER.read_text().replace('model = "Plant"', 'model = "Plant_n6"'))
    assert models(load_scenario(path, ["quadrotors=6"]))["plant"] == "Plant_n6"
    with pytest.raises(ScenarioError) as e:
        load_scenario(path, ["quadrotors=5"])
    assert str(e.value) == (f"{path}: instances.plant.model: 'Plant_n6' is Plant for 6 quadrotors, but the "
                            "scenario has quadrotors = 5: write model = \"Plant\" and set quadrotors")


def test_scenarios_with_their_own_attitude_instances_still_run_for_four(scenario_file):
    own = "".join(f'[instances.att{j}]\nmodel = "AttitudeController"\nindex = {j}\n\n' for j in range(1, 5))
    text = PAPER.read_text()
    start = text.index("[instances.att]")
    path = scenario_file(text[:start] + own + text[text.index("[record]"):])
    mine, shipped = check_scenario(path, backend="direct"), check_scenario(PAPER, backend="direct")
    assert [(c.source, c.output, c.target, c.input) for c in mine.connections] == \
        [(c.source, c.output, c.target, c.input) for c in shipped.connections]


def test_every_shipped_scenario_declares_its_attitude_controllers_once():
    declared = {}
    for path in scenario_files():
        instances = tomllib.loads(path.read_text())["instances"]
        att = [(name, t.get("per_quadrotor", False)) for name, t in instances.items()
               if t["model"] == "AttitudeController"]
        if att:
            declared[path.name] = att
    assert len(declared) >= 5 and all(att == [("att", True)] for att in declared.values()), declared
