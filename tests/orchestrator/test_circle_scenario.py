"""A user's own scenario, scenarios/circle_disturbed.toml (a circle under a constant 2 N push, written from the
docs), and the steady offset a constant disturbance leaves, against its derivation in docs/control.md
("The offset under a constant disturbance")."""
from __future__ import annotations

import math
import textwrap

import numpy as np
import pandas as pd
import pytest

from components.control.load_block import LoadController
from components.interface import vec
from orchestrator.models import from_interface, from_model_description
from orchestrator.run import run_scenario

from support.scenarios import SCENARIOS

# one worker runs all its tests, so its module fixture is made once
pytestmark = pytest.mark.xdist_group("test_circle_scenario")

CIRCLE = SCENARIOS / "circle_disturbed.toml"
F_D, M_L, M_Q, N, G, L = 2.0, 2.0, 0.755, 4, 9.81, 1.0      # the scenario's disturbance, the plant's defaults
USER_GAINS = dict(k_x=20.0, k_v=20.0, k_q=2500.0, k_omega=100.0)   # k_x = k_v = 20, the cable gains default
SCENARIO_GAINS = dict(k_x=20.0, k_v=20.0, k_q=900.0, k_omega=60.0)


def derived_offset(k_x, k_v, k_q, k_omega) -> tuple[float, float]:
    """(e_h, e_z): the steady offset along a constant horizontal |F_d| and above the reference (docs/control.md)."""
    e_h = F_D / (M_L * k_x) * (1.0 + (k_v * k_omega + k_x - G / L) / k_q)
    return e_h, F_D / (M_L * G) * (e_h - F_D / ((M_L + N * M_Q) * k_x))


def errors(result) -> tuple[np.ndarray, np.ndarray]:
    d = pd.read_csv(result.csv)
    return d["time"].to_numpy(), d[[f"ctrl.ctrl.e_x[{i}]" for i in (1, 2, 3)]].to_numpy()


@pytest.fixture(scope="module")
def circle(tmp_path_factory):
    """The scenario as the user wrote it, 10 s on the direct backend (the native models, as the FMUs)."""
    return run_scenario(CIRCLE, tmp_path_factory.mktemp("circle"), (), "direct")


def test_the_users_circle_runs_without_a_start_warning_and_tracks_to_the_derived_offset(circle):
    """heading = "auto" with the smooth start begins at the load's own heading, so nothing is far at the start.
    After 5 s (the 2 s ramp and three of the load's 1/s time constants) the error stays within the derived
    steady offset, 0.0905 m, plus 1 mm (measured: at most 0.0899 m)."""
    assert circle.status == "ok", circle.error
    assert not [w for w in circle.summary["warnings"] if "start is far" in w]
    t, e = errors(circle)
    assert t[-1] == pytest.approx(10.0)
    bound = math.hypot(*derived_offset(**USER_GAINS)) + 1e-3
    worst = float(np.max(np.linalg.norm(e[t >= 5.0], axis=1)))
    assert worst < bound, (worst, bound)


def test_a_scenario_without_metrics_scores_the_tracking_errors_the_load_controller_declares(circle, registered_fmus):  # noqa: F811
    """No [metrics] in the scenario: the run scores ctrl.e_x, which the LoadController declares its tracking
    error (its Interface, and the FMU's VendorAnnotations, so an FMU run finds it alike)."""
    t, e = errors(circle)
    scores = circle.summary["scores"]["signals"]
    assert [s["signal"] for s in scores] == [f"ctrl.ctrl.e_x[{i}]" for i in (1, 2, 3)]
    assert [s["max_abs"] for s in scores] == pytest.approx(np.max(np.abs(e), axis=0).tolist(), rel=1e-12)
    assert [s["mse"] for s in scores] == pytest.approx(np.mean(e * e, axis=0).tolist(), rel=1e-9)
    info, _ = from_model_description(registered_fmus / "LoadController.fmu")
    assert info.tracking == from_interface(LoadController().interface).tracking == tuple(vec("ctrl.e_x"))


def test_the_circle_with_the_tangent_heading_from_the_start_warns_at_initialisation_and_fails(tmp_path):
    """The pitfall the user fell into: the tangent heading asks for 90 degrees at t = 0 with the load level.
    The load controller says so at initialisation, with both fixes; the run then fails as theirs did."""
    r = run_scenario(CIRCLE, tmp_path / "tangent", ['ref.heading="tangent"'], "direct")
    said = [w for w in r.summary["warnings"] if "start is far" in w]
    assert said == ["instance 'ctrl': LoadController: the start is far from the reference: its attitude is 90 degrees "
                    "from the reference's (start_check.angle = 30.0 degrees). Fixes: heading = \"fixed\" in the "
                    "Reference, with yaw = 0 (the load's heading); or a smooth start (ramp_time > 0), from which "
                    "heading = \"auto\" turns from ramp_from_yaw = 0 (start_check = \"error\" makes this an error, "
                    "\"off\" silences it)"]
    assert r.status == "failed" and "non-finite" in r.error


HOVER = textwrap.dedent("""\
    # hover under a constant push: the steady offset of docs/control.md
    stop_time = 8.0
    step = 0.001
    [instances.ref]
    model = "Reference"
    parameters = {{ trajectory = "hover", center = [0.0, 0.0, 5.0] }}
    [instances.plant]
    model = "{plant}"
    parameters = {{ "init.load.x" = [0.0, 0.0, 5.0] }}
    [instances.dist]
    model = "Disturbance"
    parameters = {{ profile = "constant", "const.F" = [{F}, 0.0, 0.0] }}
    [instances.ctrl]
    model = "LoadController"
    step = {step}
    parameters = {{ k_x = {k_x}, k_v = {k_v}, k_R = 20.0, k_Omega = 20.0, k_q = {k_q}, k_omega = {k_omega} }}
    [instances.att]
    model = "AttitudeController"
    per_quadrotor = true
    [record]
    interval = 0.01
    variables = ["ctrl.ctrl.e_x[*]"]
    """)


@pytest.mark.parametrize("plant, step, gains", [("Plant", 0.01, USER_GAINS), ("PlantReduced", 0.001, SCENARIO_GAINS)],
                         ids=["elastic, 10 ms, default cable gains", "reduced, 1 ms, the scenarios' cable gains"])
def test_the_steady_offset_under_a_constant_force_is_the_derived_one(tmp_path, plant, step, gains):
    """8 s of hover from the reference under F_d = 2 N along x: the load's slow time constant is 1 s, so the
    transient is down to e^-8 of its 0.09 m (3e-5 m). Measured e_h: 0.08943 m against the derived 0.09020 m
    (-0.85 %) and 0.11610 m against 0.11723 m (-0.96 %), e_z: 0.00709 m against 0.00716 m and 0.00980 m against
    0.00992 m; the static bound |F_d| / (m_L k_x) = 0.05 m is off by 44 % and 57 %."""
    scenario = tmp_path / "hover.toml"
    scenario.write_text(HOVER.format(plant=plant, F=F_D, step=step, **gains))
    r = run_scenario(scenario, tmp_path / "run", (), "direct")
    assert r.status == "ok", r.error
    t, e = errors(r)
    e_h, e_z = derived_offset(**gains)
    assert e[-1, 0] == pytest.approx(e_h, rel=0.02) and e[-1, 2] == pytest.approx(e_z, rel=0.02), (e[-1], e_h, e_z)
    assert abs(e[-1, 1]) < 1e-6
    assert not e[-1, 0] == pytest.approx(F_D / (M_L * gains["k_x"]), rel=0.2)
