"""`quadload check` judges the values through the models: every problem at once, each where it was set;
and the models' warnings at initialisation (the load controller's start check)."""
from __future__ import annotations

import textwrap

import pytest

from support.scenarios import SCENARIOS

# A negative load mass, a misspelled trajectory and four attachment points on one line (the y axis):
# rank(P) = 5, the cables cannot make a moment about that line.
BAD = textwrap.dedent("""\
    stop_time = 1.0
    step = 0.001

    [instances.ref]
    model = "Reference"
    parameters = { trajectory = "cirle" }

    [instances.plant]
    model = "Plant"
    inputs = { "dist.*" = 0.0 }

    [instances.plant.parameters]
    m_L = -2.0
    "attach[1].r" = [0.0, 1.0, 0.1]
    "attach[2].r" = [0.0, -1.0, 0.1]
    "attach[3].r" = [0.0, 0.5, 0.1]
    "attach[4].r" = [0.0, -0.5, 0.1]

    [instances.ctrl]
    model = "LoadController"

    [instances.att]
    model = "AttitudeController"
    per_quadrotor = true
    """)


@pytest.fixture(params=["fmu", "direct"])
def backend_args(request, registered_fmus):  # noqa: F811
    return ["--backend", request.param] + (["--fmus", str(registered_fmus)] if request.param == "fmu" else [])


def test_check_lists_every_bad_value_with_its_file_and_key_and_exits_1(tmp_path, quadload, backend_args):  # noqa: F811
    scenario = tmp_path / "bad.toml"
    scenario.write_text(BAD)
    status, out, err = quadload("check", str(scenario), *backend_args)
    assert status == 1
    assert "order: ref -> plant -> ctrl -> att1" in out
    where = f"set in {scenario}: instances"
    assert err.splitlines() == [
        "quadload: error: 3 parameter problems:",
        f'  ref.trajectory = "cirle" ({where}.ref.parameters.trajectory): unknown trajectory \'cirle\'; allowed: '
        "paper, hover, line, circle",
        f"  plant.m_L = -2.0 ({where}.plant.parameters.m_L): must be a finite number > 0",
        f'  plant.attach[j].r = [0.0, -0.5, 0.1] ({where}.plant.parameters."attach[4].r"): the 6 x 12 allocation '
        "matrix P of attach[1].r .. attach[4].r has rank 5 < 6: the cables cannot produce every load force and "
        "moment (points collinear?)"]


def test_a_value_set_on_the_command_line_is_named_so(quadload, backend_args):  # noqa: F811
    status, _, err = quadload("check", str(SCENARIOS / "circle_disturbed.toml"), *backend_args,
                              "--set", "ctrl.k_q=0", "--set", "plant.cable.k=-1")
    assert status == 1
    assert err.splitlines()[1:] == [
        "  plant.cable.k = -1 (set by --set): must be a finite number > 0",
        "  ctrl.k_q = 0 (set by --set): gains must be finite and > 0"]


def test_check_shows_the_start_checks_warning_and_its_error_setting(quadload, backend_args):  # noqa: F811
    """The circle with the tangent heading from t = 0: the load controller, initialised on the plant's and
    the reference's initial outputs, warns of the 90 degrees; with start_check = "error" it is a problem."""
    scenario = str(SCENARIOS / "circle_disturbed.toml")
    status, _, err = quadload("check", scenario, *backend_args, "--set", 'ref.heading="tangent"')
    assert status == 0
    (warning,) = [line for line in err.splitlines() if "warning" in line]
    assert warning.startswith("quadload: warning: instance 'ctrl': LoadController: the start is far from the "
                              "reference: its attitude is 90 degrees from the reference's")
    status, _, err = quadload("check", scenario, *backend_args, "--set", 'ref.heading="tangent"',
                              "--set", 'ctrl.start_check="error"')
    assert status == 1
    assert err.splitlines()[1].startswith('  ctrl.start_check = "error" (set by --set): the start is far from the '
                                          "reference: its attitude is 90 degrees")
    status, _, err = quadload("check", scenario, *backend_args)       # as written: heading auto, smooth start
    assert status == 0 and "warning" not in err
