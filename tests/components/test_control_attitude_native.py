"""The bound that holds the AttitudeController's C model (attitude_law.c; run as the native FMU by
tests/fmus/test_native_attitude_controller.py) to the block, the numpy reference, and the random
sequences it is held on.

Both run the same formulas in the same order, so they differ by rounding only: numpy's 3x3 products and
norms may sum in another order or fuse multiply-adds (BLAS), C does neither (-ffp-contract=off).
Tolerances: |native - numpy| <= TOL U * scale, U = 2.2e-16 the double rounding unit, TOL = 32, with the
scale of each quantity from how the formulas propagate a rounding error (c: below):
  b3_d = u / |u|                        1
  f = u . R e3                          |u|
  R_d, e_R                              c
  Omega_d (a difference of R_d over dt) c / dt
  dOmega_d (a second one)               c / dt^2
  e_Omega = Omega - R^T R_d Omega_d     s = 1 + |Omega| + |Omega_d| + c / dt
  M: the gains amplify those errors: k_R / eps^2 (up to 2500 here) e_R's, k_Omega / eps e_Omega's,
     |J| the feedforward J (hat(Omega) R^T R_d Omega_d - R^T R_d dOmega_d):
                                        (k_R / eps^2) c + (k_Omega / eps) s + |J| (s (|Omega| + 1) + c / dt^2)
dt is the smallest step so far. c is the largest amplification so far (the filters carry an error on):
1 / |b3 x heading| (desired_attitude normalizes b2 = b3 x heading) times k + |dk/dth|, k = th / sin(th)
(log_so3 of the turn th between consecutive R_d; `conditioning`). Measured maxima over 400 seeded sequences (seeds
0-399), in U * scale: R_d 1.9, dOmega_d 1.3, e_R 1.1, M 1.0, f 1.0, b3_d 1.0, Omega_d 0.8, e_Omega 0.8.
TOL = 32 is 16 times the largest, so that another BLAS passes, and far below any error of the law:
mutations of attitude.c (a wrong sample count, the same-clock rule dropped, the heading order, a limit
or the dOmega_d feedforward dropped, tau_d off by 1e-4) moved the outputs by 1e9 TOL or more, and
dropping log_so3's th^2 / 6 (a relative 1.7e-9 at most) by 19 TOL. Sequences with c > 1e4 (a turn
within about 0.02 rad of pi, where log_so3 is undefined) are left out of the random test: 2 of 400.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from components.control.attitude import AttitudeController
from components.interface import vec
from components.manifold import expm_so3
from fmus.state_codec import decode, encode

from support.attitude import (COND_MAX, HOVER, conditioning, controller, feed, heading, memories, outputs, reference_run,
                              rotation_angle)


@pytest.mark.xdist_group("attitude_sequences")
def test_random_sequences_take_every_branch():
    """The 120 seeded sequences of 60 events that test_native_attitude_controller.py holds the C model to
    the block on, the limits on or off, tau_d 0 or not (module docstring: tolerances, measured maxima,
    the sequences left out): every branch of the law is taken."""
    left_out, seen = 0, dict.fromkeys(("M at M_max", "f at f_min", "f at f_max", "u below u_min",
                                                   "again", "tau_d = 0", "samples = 3", "fallback heading",
                                                   "small angle"), 0)
    for seed in range(120):
        params, events, ref = reference_run(seed)
        if max(conditioning(*m, heading(params))[1] for _, m, *_ in ref) > COND_MAX:
            left_out += 1
            continue
        for (out, mems, _, u, _), (kind, *_) in zip(ref, events):
            M = np.array([out[k] for k in vec("quad.M")])
            seen["M at M_max"] += bool(params.get("M_max")) and np.max(np.abs(M)) == params["M_max"]
            seen["f at f_min"] += out["quad.f"] == params.get("f_min", 0.0)
            seen["f at f_max"] += out["quad.f"] == params.get("f_max")
            seen["u below u_min"] += np.linalg.norm(u) <= params["u_min"]
            seen["again"] += kind == "again"
            seen["tau_d = 0"] += params["tau_d"] == 0.0
            seen["samples = 3"] += mems[1]["samples"] == 3
            seen["fallback heading"] += conditioning(*mems, heading(params))[0] == 1
        seen["small angle"] += sum(0.0 < rotation_angle(*m) < 1e-4 for _, m, *_ in ref)
    assert left_out <= 3, left_out
    assert min(seen.values()) >= 20, seen                 # every branch was taken, many times


def started(kernel: str, steps: int = 3, **params) -> AttitudeController:
    b = controller(kernel, **params)
    feed(b, HOVER, np.eye(3), np.zeros(3))
    b.initialize(0.0)
    R = expm_so3(np.array([0.2, -0.1, 0.05]))
    for k in range(steps):
        feed(b, HOVER + [0.1 * k, 0.0, 0.0], R, np.array([0.1, 0.0, -0.2]))
        b.step(k * 1e-3, 1e-3)
    return b


def test_state_round_trip_through_the_fmu_encoding():
    """get_state, JSON (as the python flavour's adapter stores it), set_state into the same and a fresh
    block: the continuation is identical."""
    def drive(b, k0, k1):
        seen = []
        for k in range(k0, k1):
            feed(b, HOVER + [np.sin(0.1 * k), 0.0, 0.0], expm_so3(np.array([0.01 * k, 0.0, 0.02])), np.array([0.1, 0.0, -0.2]))
            b.step(k * 1e-3, 1e-3)
            seen.append(outputs(b))
        return seen

    b = started("numpy")
    drive(b, 3, 10)
    state = json.loads(json.dumps(encode(b.get_state())))
    assert memories(b)[1]["samples"] == 3
    first = drive(b, 10, 30)
    for target in (b, AttitudeController()):
        target.set_state(decode(state))
        assert drive(target, 10, 30) == first
    fresh = AttitudeController()                    # a state taken before initialisation
    fresh.set_state(decode(json.loads(json.dumps(encode(controller("numpy").get_state())))))
    assert not fresh.initialized


def test_kernel_parameter_is_the_backends_choice():
    """The block is the numpy implementation whatever `kernel` says (the C model refuses a bad one:
    tests/fmus/test_native_attitude_controller.py)."""
    assert AttitudeController.interface["kernel"].start == "native"
    b = controller("fortran")
    feed(b, HOVER, np.eye(3), np.zeros(3))
    b.initialize(0.0)
    assert b.get("quad.f") == HOVER[2]
