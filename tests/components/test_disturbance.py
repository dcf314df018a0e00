"""Disturbance profiles, the CSV table and its errors, the frame convention, roll-back."""
from __future__ import annotations

import math

import numpy as np
import pytest

from components.control.disturbance import Disturbance
from components.errors import ParameterError
from components.interface import mat, vec
from components.plant.block import ElasticPlant

from support.disturbance import BAD_TABLES, HEADER


def make(**params) -> Disturbance:
    b = Disturbance()
    for k, v in params.items():
        b.set(k, v)
    b.initialize(0.0)
    return b


def FM(b):
    return np.array([b.get(k) for k in vec("dist.F")]), np.array([b.get(k) for k in vec("dist.M")])


def test_paper_profile_is_published_at_the_end_of_each_step():
    b = make(profile="paper")
    F, M = FM(b)
    assert np.allclose(F, [0, 0.5, -1.0]) and np.allclose(M, [0.2, 0.3 - 0.65, 0.0])
    b.step(0.0, 0.25)
    t = 0.25
    F, M = FM(b)
    assert np.allclose(F, [0.5 * math.sin(0.43 * t), 0.5 * math.cos(0.21 * t), 0.2 * math.sin(0.75 * t) - math.exp(-t)],
                       rtol=0, atol=1e-15)
    assert np.allclose(M, [0.2 + 0.45 * math.sin(3 * t), 0.3 - 0.65 * math.cos(1.4 * t), 0.05 * math.sin(2.1 * t)],
                       rtol=0, atol=1e-15)


def test_none_and_constant_profiles():
    assert not np.any(np.concatenate(FM(make())))
    b = make(profile="constant", **{"const.F[2]": 1.5, "const.M[3]": -0.25})
    b.step(0.0, 1.0)
    F, M = FM(b)
    assert F.tolist() == [0, 1.5, 0] and M.tolist() == [0, 0, -0.25]


def test_table_is_interpolated_linearly_and_held_outside(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text("# a comment\nM3,time,F1,F2,F3,M1,M2\n\n0,1.0,0,0,0,0,0\n4,3.0,2,-2,1,0.5,0\n")
    b = make(profile="table", **{"table.file": str(path)})
    F, M = FM(b)                                     # t = 0: before the table, first row held
    assert not np.any(F) and not np.any(M)
    for t, w in ((1.5, 0.25), (2.0, 0.5), (3.0, 1.0), (9.0, 1.0)):
        b.step(t - 0.5, 0.5)
        F, M = FM(b)
        assert np.allclose(F, w * np.array([2, -2, 1]), rtol=0, atol=1e-15)
        assert np.allclose(M, w * np.array([0.5, 0, 4]), rtol=0, atol=1e-15)


@pytest.mark.parametrize("text, where", BAD_TABLES)
def test_bad_tables_name_the_file_the_place_and_the_rule(tmp_path, text, where):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ParameterError, match=where) as e:
        make(profile="table", **{"table.file": str(path)})
    assert e.value.name == "table.file" and str(path) in str(e.value)


def test_unreadable_table_and_unknown_profile(tmp_path):
    for path in (tmp_path / "missing.csv", tmp_path):
        with pytest.raises(ParameterError, match=f"{path}: cannot be read") as e:
            make(profile="table", **{"table.file": str(path)})
        assert e.value.name == "table.file"
    with pytest.raises(ParameterError, match="profile.*'gusts'.*none, paper, constant, table"):
        make(profile="gusts")


def test_force_is_inertial_and_moment_is_in_the_load_frame_as_the_plant_reads_them():
    """At the plant's initial state the cables are unstretched (no tension), so the load feels only
    gravity and the disturbance: a = -g e3 + F/m_L and dOmega = J_L^-1 M with M in the body frame.
    The load is yawed by 90 degrees, so an inertial reading of M would show up on another axis."""
    d = make(profile="constant", **{"const.F[1]": 2.0, "const.M[1]": 1.04})
    plant = ElasticPlant()
    Rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    for k, x in zip(mat("init.load.R"), Rz.ravel()):
        plant.set(k, x)
    for k in vec("dist.F") + vec("dist.M"):
        plant.set(k, d.get(k))
    plant.initialize(0.0)
    a = np.array([plant.get(k) for k in vec("load.a")])
    dOm = np.array([plant.get(k) for k in vec("load.dOmega")])
    assert np.allclose(a, [1.0, 0.0, -9.81], rtol=0, atol=1e-12)      # m_L = 2 kg
    assert np.allclose(dOm, [1.0, 0.0, 0.0], rtol=0, atol=1e-12)      # J_L[1,1] = 1.04


@pytest.mark.parametrize("profile", ["paper", "table"])
def test_roll_back_gives_identical_outputs(tmp_path, profile):
    path = tmp_path / "d.csv"
    path.write_text(HEADER + "".join(f"{t},{math.sin(t)},{t},0,0,{math.cos(t)},1\n" for t in np.linspace(0, 2, 9)))
    b = make(profile=profile, **{"table.file": str(path)})
    b.step(0.0, 0.1)
    state = b.get_state()

    def run(block):
        out = []
        for k in range(1, 6):
            block.step(0.1 * k, 0.1)
            out.append(np.concatenate(FM(block)).tolist())
        return out

    first = run(b)
    for target in (b, Disturbance()):               # the same instance, and a fresh one
        target.set_state(state)
        assert run(target) == first
