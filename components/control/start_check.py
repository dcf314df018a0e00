"""The load controller's start check: is the start far from the reference?

At initialisation the load controller is the one component that sees both the load (the plant's
outputs) and the reference, so it judges the start, not the orchestrator. Three figures, each
against a limit the scenario can set:
- the load's distance from the reference's start position (`start_check.distance`, m);
- the angle between the load's attitude and the reference's (`start_check.angle`, degrees): the
  geometric attitude law is only known to converge from below 90 degrees, and a circle entered at
  (r, 0) with the tangent heading asks for exactly that at t = 0;
- each cable's force the law asks for at the start against the one it carries in hover (the rest
  command's), relative (`start_check.tension`): how hard the first step kicks.
Beyond a limit, `start_check` = "warn" (the default) warns with the figures and the fixes,
"error" fails the initialisation (a ParameterError naming start_check), "off" says nothing.
The C model (components/native/models/load_controller.c) words it identically.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError

MODES = ("warn", "error", "off")
# (parameter, default, unit, what it limits)
LIMITS = (
    ("start_check.distance", 0.5, "m", "the load's distance from the reference's start position"),
    ("start_check.angle", 30.0, "deg", "the angle between the load's attitude and the reference's"),
    ("start_check.tension", 1.0, "1", "a cable's force asked for at the start, departure from its hover force "
     "relative to it"),
)
TAIL = {"warn": ' (start_check = "error" makes this an error, "off" silences it)',
        "error": ' (start_check = "warn" makes this a warning, "off" silences it)'}


def check_limits(values: dict) -> tuple[str, tuple[float, float, float]]:
    """The mode and the three limits, validated in the C model's order and wording."""
    mode = values["start_check"]
    if not isinstance(mode, str) or mode not in MODES:
        raise ParameterError("start_check", f"unknown {mode!r}; allowed: {', '.join(MODES)}")
    limits = []
    for name, *_ in LIMITS:
        x = float(values[name])
        if not (math.isfinite(x) and x > 0):
            raise ParameterError(name, f"must be a finite number > 0, got {x!r}")
        limits.append(x)
    return mode, tuple(limits)


def attitude_angle(R: np.ndarray, R_d: np.ndarray) -> float:
    """The rotation angle of R_d^T R in degrees, from its trace summed in the C model's order."""
    trace = 0.0
    for i in range(3):
        for k in range(3):
            trace += float(R_d[k, i]) * float(R[k, i])
    return math.degrees(math.acos(min(1.0, max(-1.0, 0.5 * (trace - 1.0)))))


def start_report(x, R, x_d, R_d, mu_d, mu_hover, limits) -> str | None:
    """'the start is far from the reference: ...; Fixes: ...', or None when every figure is within its limit.

    x, R: the load's position and attitude; x_d, R_d: the reference's; mu_d, mu_hover: (n, 3) cable
    forces on the load the law asks for now and in hover."""
    distance_limit, angle_limit, tension_limit = limits
    far, fixes = [], []
    distance = math.sqrt(sum((float(a) - float(b)) * (float(a) - float(b)) for a, b in zip(x, x_d)))
    if distance > distance_limit:
        far.append(f"the load is {distance:.3g} m from the reference's start position "
                   f"(start_check.distance = {distance_limit!r} m)")
        fixes.append(f"a smooth start from the load in the Reference: ramp_time > 0, ramp_from_point = true, "
                     f"ramp_from = {[float(a) for a in x]!r}")
    angle = attitude_angle(R, R_d)
    if angle > angle_limit:
        heading = math.atan2(float(R[1, 0]), float(R[0, 0])) + 0.0
        far.append(f"its attitude is {angle:.3g} degrees from the reference's (start_check.angle = "
                   f"{angle_limit!r} degrees)")
        fixes.append(f'heading = "fixed" in the Reference, with yaw = {heading:.4g} (the load\'s heading)')
        fixes.append(f'a smooth start (ramp_time > 0), from which heading = "auto" turns from ramp_from_yaw = '
                     f'{heading:.4g}')
    asked = [math.sqrt(sum(float(c) * float(c) for c in row)) for row in mu_d]
    hover = [math.sqrt(sum(float(c) * float(c) for c in row)) for row in mu_hover]
    departure = [abs(a - h) / h for a, h in zip(asked, hover)]
    j = max(range(len(departure)), key=departure.__getitem__)
    if departure[j] > tension_limit:
        far.append(f"cable {j + 1} is asked for {asked[j]:.3g} N against {hover[j]:.3g} N in hover "
                   f"(start_check.tension = {tension_limit!r})")
        if not fixes:
            fixes.append("a smooth start (ramp_time > 0), or smaller load gains k_x, k_v, k_R, k_Omega")
    if not far:
        return None
    return f"the start is far from the reference: {'; '.join(far)}. Fixes: {'; or '.join(fixes)}"


def judge(model: str, mode: str, report: str | None, warn) -> None:
    """Warn (through `warn`), fail or stay silent on a start report, as `start_check` says."""
    if report is None or mode == "off":
        return
    if mode == "error":
        raise ParameterError("start_check", report + TAIL["error"])
    warn(f"{model}: {report}{TAIL['warn']}")
