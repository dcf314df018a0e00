"""Bad parameters and initial states end in a ParameterError that names them."""
from __future__ import annotations

import math

import numpy as np
import pytest

from components.errors import NumericalError, ParameterError
from components.plant.block import ElasticPlant, ReducedPlant
from components.plant.params import MAX_SUBSTEPS, PlantParams, substeps


def init_with(**values):
    b = ElasticPlant()
    for k, v in values.items():
        b.set(k, v)
    b.initialize(0.0)
    return b


@pytest.mark.parametrize("name, value", [
    ("m_L", 0.0), ("m_L", -2.0), ("m_Q", 0.0), ("m_Q", -1.0), ("L", 0.0), ("cable.k", -1.0),
    ("cable.c", -0.1), ("g", -9.81), ("m_L", math.nan), ("cable.k", math.inf), ("J_Q[2,2]", math.nan),
])
def test_bad_scalar_parameters_are_named(name, value):
    with pytest.raises(ParameterError) as e:
        init_with(**{name: value})
    assert e.value.name.split("[")[0] == name.split("[")[0]
    assert name.split("[")[0] in str(e.value)


def test_non_positive_definite_inertia_is_refused():
    with pytest.raises(ParameterError, match="J_L.*positive definite"):
        init_with(**{"J_L[1,1]": -1.0})
    with pytest.raises(ParameterError, match="J_Q.*symmetric"):
        init_with(**{"J_Q[1,2]": 0.001})


def test_attachment_points_with_rank_deficient_allocation_are_refused():
    # all four points on one line through the centre of mass: no moment about that line
    pts = {f"attach[{j}].r[{i}]": v for j, r in enumerate([(0, -1, 0), (0, -0.3, 0), (0, 0.3, 0), (0, 1, 0)], 1)
           for i, v in enumerate(r, 1)}
    with pytest.raises(ParameterError, match=r"rank 5 < 6"):
        init_with(**pts)


def test_non_orthonormal_initial_rotation_is_refused():
    with pytest.raises(ParameterError, match=r"init\.load\.R"):
        init_with(**{"init.load.R[1,2]": 1e-6})
    with pytest.raises(ParameterError, match=r"init\.quad\[3\]\.R"):
        init_with(**{"init.quad[3].R[1,1]": -1.0})     # det = -1: a reflection


def test_non_unit_initial_cable_direction_is_refused():
    with pytest.raises(ParameterError, match=r"init\.cable\[2\]\.q"):
        init_with(**{"init.cable[2].q[3]": -0.9})


def test_nan_in_initial_state_is_refused():
    with pytest.raises(ParameterError, match=r"init\..*finite"):
        init_with(**{"init.load.v[2]": math.nan})
    with pytest.raises(ParameterError, match="init.cable.1..l"):
        init_with(**{"init.cable[1].l": math.nan})


def test_nan_input_stops_the_step_with_its_name():
    b = init_with()
    b.set("quad[2].f", math.nan)
    with pytest.raises(NumericalError, match=r"quad\[j\]\.f.*t = 0"):
        b.step(0.0, 1e-3)


def test_reduced_plant_validates_too():
    b = ReducedPlant()
    b.set("m_Q", 0.0)
    with pytest.raises(ParameterError, match="m_Q"):
        b.initialize(0.0)


def test_params_object_validates_itself():
    with pytest.raises(ParameterError, match="at least 3 cables"):
        PlantParams(r=np.array([[1.0, 0, 0], [0, 1.0, 0]]))
    p = PlantParams.box()
    assert np.allclose(np.diag(p.J_L), [0.67333333, 0.17333333, 0.83333333])


def test_cable_eps_sets_stiffness_and_damping_as_the_paper_scales_them():
    """k = kbar/eps^2, c = cbar/eps; cbar = 0 means 2 sqrt(kbar m_Q); eps = 0 leaves cable.k, cable.c."""
    b = ElasticPlant()
    b.set("cable.eps", 0.02)
    b.set("cable.kbar", 2.0)
    b.initialize(0.0)
    p = b.params()
    assert p.k == pytest.approx(2.0 / 0.02**2, rel=1e-14)
    assert p.c == pytest.approx(2.0 * math.sqrt(2.0 * p.m_Q) / 0.02, rel=1e-14)
    plain = ElasticPlant()
    plain.set("cable.k", 123.0)
    plain.initialize(0.0)
    assert plain.params().k == 123.0


@pytest.mark.parametrize("name, value", [("cable.eps", -0.1), ("cable.eps", math.nan), ("cable.kbar", 0.0),
                                         ("cable.cbar", -1.0)])
def test_bad_cable_eps_parameters_are_named(name, value):
    b = ElasticPlant()
    b.set("cable.eps", 0.05)
    b.set(name, value)
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        b.initialize(0.0)


@pytest.mark.parametrize("block", [ElasticPlant, ReducedPlant])
@pytest.mark.parametrize("h", [1e19, 1e300, float.fromhex("0x1.fffffffffffffp+1023")])
def test_a_step_needing_more_than_max_substeps_is_refused_before_it_starts(block, h):
    """The integrators count sub-steps of integrator.max_step (1 ms by default) before taking any:
    10^7 is the most one step takes, so 10^4 s is the longest step, and these are refused whole."""
    b = block()
    b.initialize(0.0)
    before = b.get("load.x[3]")
    with pytest.raises(ParameterError) as e:
        b.step(0.0, h)
    assert str(e.value) == (f"parameter 'integrator.max_step': sets sub-steps of 0.001 s, so a step of {h!r} s would "
                            f"take {h / 1e-3:.3g} of them, more than the 10000000 one step may take; take shorter steps")
    assert b.get("load.x[3]") == before


def test_max_substeps_is_the_most_a_step_takes():
    assert substeps(10.0, 1e-6, "p") == MAX_SUBSTEPS == 10_000_000
    with pytest.raises(ParameterError):
        substeps(10.000001, 1e-6, "p")
