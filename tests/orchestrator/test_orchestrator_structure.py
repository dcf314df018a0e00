"""Scenario files and the connection graph: every mistake is a ScenarioError naming file and key.

The models come from the direct backend (the block interfaces), so no FMU is needed here."""
from __future__ import annotations

import pytest

from orchestrator import ScenarioError
from orchestrator.naming import DEFAULT_INDEXED_NAMES, global_name
from orchestrator.patterns import fill, match
from orchestrator.run import check_scenario
from orchestrator.scenario import load_scenario

from support.scenarios import LOOP


def check(path, *settings):
    return check_scenario(path, list(settings), backend="direct")


def error_of(path, *settings) -> str:
    with pytest.raises(ScenarioError) as e:
        check(path, *settings)
    return str(e.value)


def test_a_valid_loop_is_ordered_sources_first(scenario_file):
    st = check(scenario_file(LOOP))
    assert st.order == ("integrator", "gain")  # the gain has feedthrough, the integrator not
    assert [(c.source, c.output, c.target, c.input) for c in st.connections] == [
        ("integrator", "x", "gain", "u"), ("gain", "y", "integrator", "u")]


@pytest.mark.parametrize("connection, key, says", [
    ('"gain.u" = "nobody.x"', 'connections."gain.u"', "unknown instance 'nobody'"),
    ('"gain.u" = "integrator.xx"', 'connections."gain.u"', "ToyIntegrator has no variable 'xx' (did you mean x?)"),
    ('"gain.uu" = "integrator.x"', 'connections."gain.uu"', "ToyGain has no variable 'uu'"),
    ('"gain.u" = "integrator.steps"', 'connections."gain.u"', "type mismatch: integrator.steps is Integer, gain.u is Real"),
    ('"gain.y" = "integrator.x"', 'connections."gain.y"', "'y' of ToyGain is output, not input"),
    ('"gain.u" = "integrator.gain"', 'connections."gain.u"', "'gain' of ToyIntegrator is parameter, not output"),
    ('"gain.u" = "gain.y"', 'connections."gain.u"', "would feed its own instance"),
])
def test_bad_connections_are_named(scenario_file, connection, key, says):
    text = LOOP.replace('"gain.u" = "integrator.x"', connection)
    if '"gain.u"' not in connection:
        text = text.replace('[connections]', '[connections]\n"gain.u" = "integrator.x"')
    path = scenario_file(text)
    message = error_of(path)
    assert message.startswith(f"{path}: {key}: ") and says in message, message


def test_an_input_without_source_or_start_value_is_named(scenario_file):
    path = scenario_file(LOOP.replace('"integrator.u" = "gain.y"', ""))
    message = error_of(path)
    assert f"{path}: instances.integrator: inputs with no source and no start value: u." in message
    check(scenario_file(LOOP.replace('"integrator.u" = "gain.y"', "") + "\n[instances.integrator.inputs]\nu = 1.0\n",
                        "with_start"))


def test_an_algebraic_loop_is_reported_with_its_cycle(scenario_file):
    path = scenario_file("""
        stop_time = 1.0
        step = 0.1
        [instances.a]
        model = "ToyGain"
        inputs = { enabled = true }
        [instances.b]
        model = "ToyGain"
        inputs = { enabled = true }
        [connections]
        "a.u" = "b.y"
        "b.u" = "a.y"
        """)
    message = error_of(path)
    assert "algebraic loop among feedthrough instances a -> b -> a (a.y -> b.u; b.y -> a.u)" in message


def test_an_input_has_one_source_and_the_default_rule_must_be_unambiguous(scenario_file):
    twice = scenario_file(LOOP + '"integrator.*" = "gain.y"\n', "twice")
    assert "integrator.u is already fed by" in error_of(twice)
    ambiguous = scenario_file("""
        stop_time = 1.0
        step = 0.1
        [indexed_names]
        "u" = "x"
        [instances.a]
        model = "ToyIntegrator"
        inputs = { u = 1.0 }
        [instances.b]
        model = "ToyIntegrator"
        inputs = { u = 1.0 }
        [instances.c]
        model = "ToyGain"
        index = 1
        inputs = { enabled = true }
        """, "ambiguous")
    assert ("c.u (global name 'x') matches several outputs: a.x, b.x; connect it explicitly"
            in error_of(ambiguous))


def test_the_default_rule_with_indexed_instances(scenario_file):
    """Two copies of gain -> integrator, told apart by `index`: u and y of copy j are both 'cmd[j]'
    globally, so each integrator reads the gain of its own index (and not its own instance)."""
    text = """
        stop_time = 0.1
        step = 0.01
        [indexed_names]
        "u" = "cmd[{index}]"
        "y" = "cmd[{index}]"
        """
    for j in (1, 2):
        text += f"""
        [instances.integrator{j}]
        model = "ToyIntegrator"
        index = {j}
        [instances.gain{j}]
        model = "ToyGain"
        index = {j}
        inputs = {{ u = {j}.0, enabled = true }}
        """
    st = check(scenario_file(text))
    assert sorted((c.source, c.target) for c in st.connections) == [("gain1", "integrator1"), ("gain2", "integrator2")]
    # and the rule by itself: the project's convention for per-quadrotor instances
    assert global_name("quad.R[1,2]", 3, DEFAULT_INDEXED_NAMES) == "quad[3].R[1,2]"
    assert global_name("u[2]", 3, DEFAULT_INDEXED_NAMES) == "ctrl.u[3,2]"
    assert global_name("e_R[1]", 3, DEFAULT_INDEXED_NAMES) == "e_R[1]"
    assert global_name("quad.f", None, DEFAULT_INDEXED_NAMES) == "quad.f"


def test_the_default_rule_connects_equal_global_names(scenario_file):
    """Gain y -> integrator u by renaming: gain index 1 publishes y as 'u', the integrator reads it."""
    st = check(scenario_file("""
        stop_time = 0.1
        step = 0.01
        [indexed_names]
        "y" = "u"
        [instances.gain]
        model = "ToyGain"
        index = 1
        inputs = { u = 1.0, enabled = true }
        [instances.integrator]
        model = "ToyIntegrator"
        """))
    assert [(c.source, c.output, c.target, c.input, c.origin) for c in st.connections] == [
        ("gain", "y", "integrator", "u", "default rule")]


def test_patterns_capture_and_fill():
    assert match("plant.cable[*].q[*]", "plant.cable[2].q[3]") == ("2", "3")
    assert match("load.x[*]", "load.xx[1]") is None
    assert fill("quad[{index}].*", ("R[1,2]",), index=4) == "quad[4].R[1,2]"


@pytest.mark.parametrize("text, key, says", [
    ("stop_tim = 1.0", "stop_tim", "unknown key (did you mean stop_time?)"),
    ('stop_time = "soon"', "stop_time", "must be a number of seconds, got 'soon'"),
    ("stop_time = -1.0", "stop_time", "must be > 0 s"),
    ('stop_time = 1.0\ncoupling = "parallel"', "coupling", "must be one of gauss-seidel, jacobi"),
    ("stop_time = 1.0\nstep = 0.3", "stop_time", "must be a whole number of steps of every instance"),
    ("stop_time = 1.0\nstep = 1e-10", "step", "is not a whole number of nanoseconds"),
    ("stop_time = 1.0\nstep = 0.1\n[record]\ninterval = 0.15", "record.interval", "whole multiple of the base step"),
    ("stop_time = 1.0\nstep = 0.1\n[instances.i]\nmodel = 'ToyIntegrator'\nspeed = 2", "instances.i.speed",
     "unknown key; allowed here: model, step, index, per_quadrotor, parameters, inputs"),
])
def test_scenario_errors_name_file_and_key(scenario_file, text, key, says):
    if "[instances" not in text:
        text += "\n[instances.i]\nmodel = 'ToyIntegrator'\nstep = 0.1\n" if "step" not in text else \
                "\n[instances.i]\nmodel = 'ToyIntegrator'\n"
    path = scenario_file(text)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{path}: {key}: ") and says in str(e.value), str(e.value)


@pytest.mark.parametrize("setting, says", [
    ('parameters = { gian = 2.0 }', 'instances.integrator.parameters.gian: ToyIntegrator has no variable '
                                    "'gian' (did you mean gain?)"),
    ('parameters = { u = 2.0 }', "instances.integrator.parameters.u: 'u' of ToyIntegrator is input, not parameter"),
    ('parameters = { gain = "big" }', "instances.integrator.parameters.gain: integrator.gain must be a number (Real)"),
    ('parameters = { "z*" = 1.0 }', "pattern 'z*' matches no parameter of integrator (ToyIntegrator)"),
    ('model = "Nope"', "instances.integrator.model: unknown model 'Nope'; registered: ToyIntegrator"),
])
def test_bad_instance_settings_name_file_and_key(scenario_file, setting, says):
    path = scenario_file(LOOP.replace('[instances.integrator]\n    model = "ToyIntegrator"',
                                      f'[instances.integrator]\n    model = "ToyIntegrator"\n    {setting}'
                                      if "model" not in setting else f'[instances.integrator]\n    {setting}'))
    message = error_of(path)
    assert message.startswith(f"{path}: ") and says in message, message


def test_missing_files_are_named(tmp_path, scenario_file):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "absent.toml")
    path = scenario_file(LOOP)
    with pytest.raises(ScenarioError) as e:
        check_scenario(path, backend="fmu", fmu_dir=tmp_path / "no_fmus")
    assert f"{path}: instances.integrator.model: no FMU for model 'ToyIntegrator'" in str(e.value)
    assert str(tmp_path / "no_fmus" / "ToyIntegrator.fmu") in str(e.value)
    broken = scenario_file("stop_time = [", "broken")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(broken)


def test_command_line_settings(scenario_file):
    path = scenario_file(LOOP)
    st = check(path, "gain.k=1e5", "stop_time=2", "integrator.x0=0.5", "record.interval=0.02")
    assert st.instance("gain").values["k"] == 1e5 and st.instance("integrator").values["x0"] == 0.5
    assert st.scenario.stop == 2 * 10**9 and st.scenario.record_interval == 2 * 10**7
    message = error_of(path, "gain.kk=3")
    assert message.startswith("--set: gain.kk=3: ToyGain has no variable 'kk'"), message
    with pytest.raises(ScenarioError, match=r"^--set: stop_time: must be a number of seconds"):
        load_scenario(path, ["stop_time=soon"])


def test_command_line_settings_for_every_instance_a_pattern_names(scenario_file):
    """'*' in the instance part: the same setting for each matching instance (how sweeps set att1..att4)."""
    sc = load_scenario(scenario_file(LOOP), ["*.enabled=false", "instances.gain*.step=0.02", "stop_time=1"])
    settings = {i.name: [(s.name, s.value) for s in i.settings if s.table == "--set"] for i in sc.instances}
    assert settings == {"integrator": [("enabled", False)], "gain": [("enabled", False)]}
    assert {i.name: i.step for i in sc.instances} == {"integrator": 10**7, "gain": 2 * 10**7}
    with pytest.raises(ScenarioError, match=r"^--set: att\*\.eps=0\.1: 'att\*' matches no instance; instances: "):
        load_scenario(scenario_file(LOOP), ["att*.eps=0.1"])


def test_a_relative_file_in_a_scenario_is_found_next_to_the_scenario(scenario_file, tmp_path, monkeypatch):
    """'table.file = "wind.csv"' means the file beside the scenario, wherever the run starts from;
    on the command line (--set) a relative path is the user's, relative to the working directory."""
    path = scenario_file('stop_time = 1.0\nstep = 0.01\n[instances.dist]\nmodel = "Disturbance"\n'
                         'parameters = { profile = "table", "table.file" = "wind.csv" }\n')
    monkeypatch.chdir(tmp_path.parent)
    value = {s.name: s.value for s in load_scenario(path).instance("dist").settings}["table.file"]
    assert value == str(tmp_path / "wind.csv")
    cli = load_scenario(path, ["dist.table.file=gust.csv"]).instance("dist").settings
    assert [s.value for s in cli if s.name == "table.file"] == [str(tmp_path / "wind.csv"), "gust.csv"]
    (tmp_path / "wind.csv").write_text("time,F1,F2,F3,M1,M2,M3\n0,1,2,3,0,0,0\n1,1,2,3,0,0,0\n")
    from orchestrator.run import run_scenario
    r = run_scenario(path, tmp_path / "out", ["record.variables=['dist.dist.F[2]']"], "direct")
    assert r.status == "ok", r.error
    assert r.csv.read_text().splitlines()[-1].endswith(",2.0")
