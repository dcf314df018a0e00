"""The LoadController block: plant and reference signals in, thrust vectors u_j out.

Direct feedthrough and no memory: `evaluate` (called by setup, by every do_step and by `get` after
an input changed) applies the law to the inputs present, whatever time they belong to.

Inputs: a NaN or Inf is always an error. A cable direction that is not a unit vector, or a load or
reference attitude that is not a rotation, is an error from the second step on; before that (at
initialisation and in the first step) it is taken for a connector that no value has reached yet
(FMPy's SSP runner starts every connector at 0.0), and the outputs are the rest command: the law's
outputs for the load at rest, level, with vertical cables, on its reference (each quadrotor's
share of the weight, zero errors). A warning says so, once (Block.not_yet_valid).

This block is the numpy implementation, LoadLaw, the reference. Its C twin is the LoadController
model (components/native/models/load_controller.c around load_law.c, checks included), which the
backends run unless `kernel` = "numpy"; the two agree to rounding and give the same errors with
the same messages (tests/fmus/test_native_load_controller.py).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..block import Block
from ..errors import NumericalError, ParameterError
from ..interface import Interface, Variable, mat, variables, vec
from ..kernel import kernel_variable
from ..manifold import E3, manifold_problem
from ..plant.interface import plant_interface
from ..plant.params import PlantParams
from .load import GAIN_NAMES, LoadGains, LoadLaw, LoadState, reference_series
from .reference import POS_NAMES, RATE_NAMES, reference_outputs
from .start_check import LIMITS, MODES, check_limits, judge, start_report

GAIN_DOC = {
    "k_x": ("1/s2", "load position gain (paper: 600)"),
    "k_v": ("1/s", "load velocity gain (paper: 600)"),
    "k_R": ("N.m", "load attitude gain"),
    "k_Omega": ("N.m.s", "load angular velocity gain"),
    "k_q": ("1/s2", "cable direction gain"),
    "k_omega": ("1/s", "cable angular velocity gain"),
}
# (name, shape, unit, description) of the outputs; shape "n" is per cable
OUTPUTS = (
    ("u", "n", "N", "thrust vector of quadrotor j (inertial frame)"),
    ("q_d", "n", "1", "desired direction of cable j"),
    ("w_d", "n", "rad/s", "desired angular velocity of cable j"),
    ("dw_d", "n", "rad/s2", "time derivative of the desired angular velocity of cable j"),
    ("mu_d", "n", "N", "allocated cable force mu~_j on the load (minimum norm)"),
    ("mu", "n", "N", "part of mu~_j along the cable, q_j q_j^T mu~_j"),
    ("e_q", "n", "1", "cable direction error q_d x q"),
    ("e_omega", "n", "rad/s", "cable angular velocity error"),
    ("e_x", 3, "m", "load position error"),
    ("e_v", 3, "m/s", "load velocity error"),
    ("e_R", 3, "1", "load attitude error"),
    ("e_Omega", 3, "rad/s", "load angular velocity error"),
    ("F", 3, "N", "desired total cable force on the load F~ (inertial)"),
    ("M", 3, "N.m", "desired total cable moment on the load M~ (load frame)"),
    ("a", 3, "m/s2", "load acceleration used in a_j"),
    ("dOmega", 3, "rad/s2", "load angular acceleration used in a_j"),
)
REST = "the outputs are the rest command (load at rest, level, cables vertical)"


def _names(name: str, shape, n: int) -> list[str]:
    return mat(f"ctrl.{name}", n, 3) if shape == "n" else vec(f"ctrl.{name}")


def load_interface(n: int = 4) -> Interface:
    plant = plant_interface(n, reduced=True)
    attach = [x for j in range(1, n + 1) for x in vec(f"attach[{j}].r")]
    params = [plant[x] for x in ["m_L", *mat("J_L"), "m_Q", "L", "g", *attach]]
    d = LoadGains()
    params += [Variable(g, "parameter", getattr(d, g), *GAIN_DOC[g]) for g in GAIN_NAMES]
    params.append(Variable("accel_source", "parameter", "model", "",
                           "load acceleration in a_j: 'model' (closed-loop, exact on the reduced model) or "
                           "'measured' (the plant's load.a, load.dOmega)", "String"))
    params.append(Variable("start_check", "parameter", MODES[0], "",
                           f"a start far from the reference (the limits below) at initialisation: {', '.join(MODES)}",
                           "String"))
    params += [Variable(name, "parameter", default, unit, f"start_check's limit on {what}")
               for name, default, unit, what in LIMITS]
    params.append(kernel_variable())
    state = vec("load.x") + vec("load.v") + mat("load.R") + vec("load.Omega") + vec("load.a") + vec("load.dOmega")
    for j in range(1, n + 1):
        state += vec(f"cable[{j}].q") + vec(f"cable[{j}].omega")
    inputs = [replace(plant[x], causality="input") for x in state] + reference_outputs("input")
    outputs = []
    for name, shape, unit, what in OUTPUTS:
        outputs += variables(_names(name, shape, n), "output", [0.0] * (3 * n if shape == "n" else 3), unit, what)
    return Interface(model_name="LoadController",
                     description=f"Geometric load position/attitude controller (the paper's sec5) for {n} quadrotors.",
                     variables=tuple(params + inputs + outputs), feedthrough=True, default_step=1e-3,
                     tracking=tuple(vec("ctrl.e_x")))


class LoadController(Block):
    def __init__(self, n: int = 4):
        self.n = n
        self.interface = load_interface(n)
        super().__init__()
        js = range(1, n + 1)
        self._q = [vec(f"cable[{j}].q") for j in js]
        self._w = [vec(f"cable[{j}].omega") for j in js]
        self._out = [(name, _names(name, shape, n)) for name, shape, _, _ in OUTPUTS]
        self._all_out = [x for _, names in self._out for x in names]
        # every input is read once per evaluate into one array; these are the groups' positions in it
        self._inputs = [v.name for v in self.interface.of("input")]
        at = {name: i for i, name in enumerate(self._inputs)}

        def index(names):
            return np.array([at[x] for x in names])
        self._load_idx = [index(names) for names in (vec("load.x"), vec("load.v"), mat("load.R"), vec("load.Omega"),
                                                     vec("load.a"), vec("load.dOmega"))]
        self._q_idx = np.array([index(q) for q in self._q])
        self._w_idx = np.array([index(w) for w in self._w])
        self._ref_idx = [(k, index(vec(f"ref.{k}"))) for k in POS_NAMES + RATE_NAMES]
        self._ref_R_idx = index(mat("ref.R"))
        self._out_group = [name for name, names in self._out for _ in names]

    def law(self) -> LoadLaw:
        v = self.values
        m_L, m_Q, L, g = self.param_vector(["m_L", "m_Q", "L", "g"])
        J_L = np.array(self.param_vector(mat("J_L"))).reshape(3, 3)
        r = np.array([self.param_vector(vec(f"attach[{j}].r")) for j in range(1, self.n + 1)])
        p = PlantParams(m_L=m_L, J_L=J_L, m_Q=m_Q, L=L, g=g, r=r)
        gains = LoadGains(*(float(v[k]) for k in GAIN_NAMES))
        if not isinstance(v["accel_source"], str):
            raise ParameterError("accel_source", f"must be a string, got {v['accel_source']!r}")
        return LoadLaw(p, gains, v["accel_source"])

    def setup(self, start_time: float) -> None:
        self.prepare()
        self.evaluate()
        self.check_start()

    def prepare(self) -> None:
        """The law and the rest command, from the parameters."""
        self._law = self.law()
        self._start_mode, self._start_limits = check_limits(self.values)
        self._rest = self.rest_command()

    def rest_command(self) -> dict:
        """Outputs for the load at rest, level, cables vertical, on its reference."""
        n, zero = self.n, np.zeros(3)
        rest = LoadState(zero, zero, np.eye(3), zero, np.tile(-E3, (n, 1)), np.zeros((n, 3)), zero, zero)
        d = {k: zero for k in POS_NAMES + RATE_NAMES}
        d["R"] = np.eye(3)
        return self.output_values(self._law(rest, reference_series(d)))

    def check_start(self) -> None:
        """The start check (start_check.py) on the inputs of initialisation, unless they are not valid yet
        (the rest command is out then, and its warning says why)."""
        s, d = self.split(self.input_array())
        if self.input_problem(s, d) is not None:
            return
        names = _names("mu_d", "n", self.n)
        asked = np.array([self.values[k] for k in names]).reshape(self.n, 3)
        hover = np.array([self._rest[k] for k in names]).reshape(self.n, 3)
        report = start_report(s.x, s.R, d["x"], d["R"], asked, hover, self._start_limits)
        judge(self.interface.model_name, self._start_mode, report, self.warn)

    def do_step(self, t: float, h: float) -> None:
        self.evaluate()

    def inputs(self) -> tuple[LoadState, dict]:
        """The load state and the reference's raw values (NaN or Inf: NumericalError naming the input)."""
        u = self.input_array()
        self.check_finite(u)
        return self.split(u)

    def input_array(self) -> np.ndarray:
        v = self.values
        return np.array([v[k] for k in self._inputs], dtype=float)

    def check_finite(self, u: np.ndarray) -> None:
        """NumericalError naming the first input that is NaN or Inf, as it was set."""
        finite = np.isfinite(u)
        if not finite.all():
            bad = self._inputs[int(np.argmin(finite))]
            raise NumericalError(f"{self.interface.model_name}: input {bad} is {self.values[bad]}")

    def split(self, u: np.ndarray) -> tuple[LoadState, dict]:
        """The load state and the reference's raw values in the array of every input."""
        x, vel, R, Om, a, dOm = (u[i] for i in self._load_idx)
        s = LoadState(x, vel, R.reshape(3, 3), Om, u[self._q_idx], u[self._w_idx], a, dOm)
        d = {k: u[i] for k, i in self._ref_idx}
        d["R"] = u[self._ref_R_idx].reshape(3, 3)
        return s, d

    @staticmethod
    def input_problem(s: LoadState, d: dict) -> str | None:
        """The first input off its manifold, or None."""
        checks = [("load.R", s.R, "R"), ("ref.R", d["R"], "R")]
        checks += [(f"cable[{j}].q", q, "S2") for j, q in enumerate(s.q, 1)]
        return next((p for p in (manifold_problem(*c) for c in checks) if p), None)

    def output_values(self, out: dict) -> dict:
        parts = [np.ravel(out[name]) for name, _ in self._out]
        x = np.concatenate(parts)
        self.check_outputs(x)
        return dict(zip(self._all_out, x.tolist()))

    def check_outputs(self, x: np.ndarray) -> None:
        """NumericalError naming the first output group with a NaN or Inf (one check for all first)."""
        if not np.all(np.isfinite(x)):
            name = self._out_group[int(np.argmin(np.isfinite(x)))]
            raise NumericalError(f"{self.interface.model_name}: ctrl.{name} is not finite")

    def evaluate(self) -> None:
        s, d = self.inputs()
        if self.not_yet_valid(self.input_problem(s, d), REST):
            self.values.update(self._rest)
            return
        self.values.update(self.output_values(self._law(s, reference_series(d))))

    def restore_hidden_state(self, hidden) -> None:
        if self.initialized and not hasattr(self, "_law"):
            self.prepare()
