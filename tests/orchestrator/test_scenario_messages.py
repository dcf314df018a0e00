"""Mistakes in a scenario or on the command line name the key and suggest the closest name; times that are
not numbers say so."""
from __future__ import annotations

import pytest

from support.scenarios import SCENARIOS

LOOP = SCENARIOS / "toy_loop.toml"


@pytest.mark.parametrize("setting, message", [
    ("plnt.m_L=3", "--set: plnt.m_L=3: no instance 'plnt'; instances: integrator, gain"),
    ("integrater.x0=3", "--set: integrater.x0=3: no instance 'integrater' (did you mean integrator?); instances: "
                        "integrator, gain"),
    ("instances.gian.step=0.02", "--set: instances.gian.step=0.02: no instance 'gian' (did you mean gain?); "
                                 "instances: integrator, gain"),
    ("gain.kk=1", "--set: gain.kk=1: ToyGain has no variable 'kk' (did you mean k?)"),
    ("stop_tme=2", "--set: stop_tme: unknown key (did you mean stop_time?)"),
    ('step="1ms"', "--set: step: must be a number of seconds, got '1ms'"),
    ('record.interval="10 ms"', "--set: record.interval: must be a number of seconds, got '10 ms'"),
    ("stop_time=true", "--set: stop_time: must be a number of seconds, got true"),
])
def test_a_command_line_mistake_is_named_with_the_closest_name(quadload, setting, message):  # noqa: F811
    status, _, err = quadload("check", LOOP, "--backend", "direct", "--set", setting)
    assert status == 1 and err.startswith(f"quadload: error: {message}"), err


def test_a_time_in_the_file_that_is_not_a_number_says_so(quadload, scenario_file):  # noqa: F811
    path = scenario_file(LOOP.read_text().replace("step = 0.01", 'step = "10ms"'))
    status, _, err = quadload("check", path, "--backend", "direct")
    assert status == 1 and err == f"quadload: error: {path}: step: must be a number of seconds, got '10ms'\n"


def test_an_instance_added_by_the_command_line_is_still_allowed(quadload):  # noqa: F811
    status, out, err = quadload("check", LOOP, "--backend", "direct", "--set", 'instances.g2.model="ToyGain"',
                                "--set", "instances.g2.step=0.01", "--set", "g2.enabled=true", "--set", "g2.u=0.0")
    assert status == 0, err
    assert "3 instances" in out
