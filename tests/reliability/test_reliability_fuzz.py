"""Property-based fuzzing (hypothesis) of what users hand the orchestrator: scenario files
(structure and values), --set assignments, the plant's parameters and the Disturbance's CSV table.

Every case must end in a completed run or in the project's own error (a QuadloadError) whose
message names the file (or --set), the key and what is allowed: never another exception, never a
hang (each case runs under a wall-clock alarm). The direct backend and tiny stop times keep it fast;
the example counts are fixed, and derandomize=True makes every run try the same cases.
"""
from __future__ import annotations

import contextlib
import json
import math
import re
import signal
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument

import components.block  # noqa: F401  (CallingSequenceError: a QuadloadError a block may raise)
import components.errors
from components.errors import QuadloadError
from orchestrator import timebase
from orchestrator.errors import ScenarioError
from orchestrator.run import check_scenario, run_scenario
from orchestrator.scenario import INSTANCE, OVERRIDE, RECORD, TOP, load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
BASES = ("toy_loop", "toy_multirate", "toy_fault", "plant_hover")
FUZZ = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
MANY = settings(FUZZ, max_examples=300)  # for the cheap cases
CASE_SECONDS = 20  # a case taking longer is a hang
MAX_TOY_STEPS = 3000  # run a checked scenario only if it is this short (else: only check it) ...
MAX_PLANT_SECONDS = 0.03  # ... and simulates at most this long if it has a plant


class Hang(BaseException):
    """Not an Exception: nothing in the code under test may catch and wrap it."""


@contextlib.contextmanager
def alarm(seconds: float = CASE_SECONDS):
    def expire(*_):
        raise Hang(f"no result after {seconds} s")
    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _subclasses(cls):
    out = {cls}
    for c in cls.__subclasses__():
        out |= _subclasses(c)
    return out


# what a failed run's error says: the instance and call, and (direct backend) the block's exception type
# a Python block's failure ("fmi2DoStep failed at ...: Type: detail") or a native model's, whose log
# message names the model's call ("fmi2DoStep returned discard at ...: Plant.do_step(t=.., h=..) failed: Type: detail")
FAILED_CALL = re.compile(r"instance '(?P<instance>\w+)': (?P<call>fmi2\w+) (?:failed|returned (?:error|discard)) "
                         r"at t = \S+ s: (?:\w+\.\w+(?:\([^)]*\))? failed: )?(?P<type>\w+): (?P<detail>.+)", re.S)
GUARD = re.compile(r"instance '\w+': (recorded value \S+|output \S+) is \S+ at t = \S+ s(: it feeds .+)?\Z")


# -- TOML text from Python values (tomllib reads only) -----------------------------------------
def toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else toml_string(k)


def toml_string(s: str) -> str:
    return json.dumps(s).replace("\x7f", "\\u007f")  # JSON escapes are TOML escapes, but for DEL


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else {"inf": "inf", "-inf": "-inf"}.get(repr(v), "nan")
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_text(data: dict) -> str:
    return "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in data.items())


def base(name: str) -> dict:
    return tomllib.loads((SCENARIOS / f"{name}.toml").read_text())


# -- what every case must end in -----------------------------------------------------------------
def check_scenario_error(e: ScenarioError, path) -> None:
    """File (or --set) first, then the key, then what is wrong or allowed."""
    text = str(e)
    assert e.where in (str(path), "--set"), text
    assert text.startswith(f"{e.where}: "), text
    if e.key:
        assert text.startswith(f"{e.where}: {e.key}: ") and len(text) > len(f"{e.where}: {e.key}: ") + 5, text
    else:  # only for what concerns the whole file, or a --set without a key
        assert re.search(r"not valid TOML|no such scenario file|cannot read|not a scenario file|nested more than|"
                         r"expected KEY=VALUE", text), text


def check_failed_run(error: str, structure) -> None:
    """A failed run names instance, call and time; an exception inside a block must be the project's
    (but for ToyFaulty, whose job is to raise a RuntimeError)."""
    if GUARD.match(error):
        return
    m = FAILED_CALL.match(error)
    assert m, error
    if m["type"] == "RuntimeError" and structure.instance(m["instance"]).model.name == "ToyFaulty":
        return
    project_errors = {c.__name__ for c in _subclasses(QuadloadError)}  # now that the blocks are imported
    assert m["type"] in project_errors, f"a block raised {m['type']}, not a QuadloadError: {error}"


def note(kind: str) -> None:
    """Count outcomes in hypothesis' statistics (pytest --hypothesis-show-statistics)."""
    try:
        event(kind)
    except InvalidArgument:  # not inside a hypothesis test
        pass


def plant_seconds(sc) -> float:
    return timebase.to_seconds(sc.stop - sc.start) if any(i.model.startswith("Plant") for i in sc.instances) else 0.0


def outcome(path: Path, assignments, out: Path):
    """Check, then run if short: a RunResult, a ScenarioError, or 'checked' (too long to run here)."""
    with alarm():
        try:
            structure = check_scenario(path, assignments, "direct")
        except ScenarioError as e:
            check_scenario_error(e, path)
            note("scenario error")
            return e
        sc = structure.scenario
        if (sc.stop - sc.start) // sc.base_step > MAX_TOY_STEPS or plant_seconds(sc) > MAX_PLANT_SECONDS:
            note("checked only (too long to run)")
            return "checked"
        r = run_scenario(path, out, assignments, "direct")
    if r.status != "ok":
        check_failed_run(r.error, structure)
    note(f"run {r.status}")
    return r


# -- strategies ------------------------------------------------------------------------------------
KNOWN_KEYS = sorted({*TOP, *INSTANCE, *OVERRIDE, *RECORD, "plant", "gain", "integrator", "x0", "k", "u", "y",
                     "m_L", "cable.k", "quad[*].f", "init.load.x", "enabled", "fail_time", "message"})
keys = st.one_of(st.sampled_from(KNOWN_KEYS), st.text(st.characters(exclude_categories=("Cs",)), max_size=12))
times = st.one_of(
    st.sampled_from([0, 0.0, 0.001, 0.0005, 0.002, 0.01, 0.1, 1, 1e-9, 1.5e-9, 1e-10, 1 / 3, -0.001, 1e300]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10, max_value=10**25),
    st.integers(min_value=1, max_value=500).map(lambda k: k * 0.001))
texts = st.one_of(st.sampled_from(["Plant", "ToyGain", "ToyIntegrator", "ToyFaulty", "gauss-seidel", "jacobi",
                                   "linear", "hold", "gain.u", "integrator.x", "*", "*.*", "plant.quad[*].f",
                                   "../x", "nope.nope", "", "gain.", ".u"]),
                  st.text(st.characters(exclude_categories=("Cs",)), max_size=15))
scalars = st.one_of(st.booleans(), st.integers(min_value=-2**70, max_value=2**70), times, texts)
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(keys, inner, max_size=4)), max_leaves=8)


def paths(node, prefix=()):
    """Every key path in a TOML document (into tables and arrays)."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        yield prefix + (k,)
        yield from paths(v, prefix + (k,))


def parent(doc, path):
    node = doc
    for k in path[:-1]:
        node = node[k]
    return node


@st.composite
def mutated_scenarios(draw):
    """A scenario of scenarios/ with 1 to 4 random edits: a value replaced, a key removed or added."""
    name = draw(st.sampled_from(BASES))
    doc = base(name)
    if name == "plant_hover":
        doc["stop_time"] = 0.005  # short enough to run
    for _ in range(draw(st.integers(1, 3))):
        all_paths = sorted(paths(doc), key=repr)
        op = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if not all_paths or op == "add":
            tables = [()] + [p for p in all_paths if isinstance(parent(doc, p + ("",)), dict)]
            where = draw(st.sampled_from(tables))
            parent(doc, where + ("",))[draw(keys)] = draw(values)
            continue
        path = draw(st.sampled_from(all_paths))
        container = parent(doc, path)
        if op == "delete":
            del container[path[-1]]
        else:
            is_time = path[-1] in ("stop_time", "start_time", "step", "base_step", "interval")
            container[path[-1]] = draw(times if is_time else values)
    return name, doc


# -- scenario files ----------------------------------------------------------------------------------
BOMB = {"stop_time": 0.1, "step": 0.01, "instances": {"a" * 60: {"model": "ToyIntegrator", "inputs": {"u": 1.0}}},
        "record": {"variables": ["*a" * 14 + "*b"]}}  # exponential for a backtracking matcher


@MANY
@example(case=("toy_loop", BOMB))
@example(case=("toy_loop", {**base("toy_loop"), "stop_time": 10**5000 // 10**4990}))
@given(case=mutated_scenarios())
def test_mutated_scenarios_run_or_fail_with_a_scenario_error(tmp_path_factory, case):
    name, doc = case
    folder = tmp_path_factory.mktemp(name)
    path = folder / f"{name}.toml"
    path.write_text(toml_text(doc), encoding="utf-8")
    outcome(path, (), folder / "out")


@MANY
@example(text="stop_time = " + "9" * 5000)  # tomllib raises ValueError, not TOMLDecodeError
@given(text=st.one_of(st.text(max_size=200), st.binary(max_size=200).map(lambda b: b.decode("latin-1"))))
def test_any_text_as_a_scenario_file_is_a_scenario_error_or_a_scenario(tmp_path_factory, text):
    folder = tmp_path_factory.mktemp("text")
    path = folder / "s.toml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    outcome(path, (), folder / "out")


def test_undecodable_and_missing_files_are_scenario_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b'stop_time = 1.0\ndescription = "\xff\xfe"\n')
    for path in (bad, tmp_path / "none.toml", tmp_path):
        with pytest.raises(ScenarioError) as e:
            load_scenario(path)
        check_scenario_error(e.value, path)


assignment_keys = st.one_of(
    st.sampled_from(["stop_time", "step", "start_time", "base_step", "coupling", "extrapolation", "record.interval",
                     "record.variables", "record", "instances", "instances.gain.step", "instances.gain.model",
                     "instances.gain", "gain.k", "gain.u", "gain.y", "gain.enabled", "integrator.x0",
                     "integrator.gain", "gain", "auto_connect", "overrides", "connections.gain.u", "fmus.ToyGain",
                     "indexed_names.quad.*", "nope", "a.b.c", ".", "..", "stop_time.x", "gain.k.j", "gain.*"]),
    st.text(max_size=12))
assignment_values = st.one_of(st.sampled_from(["1", "0", "-1", "0.001", "1e-9", "inf", "nan", "true", "[1, 2]",
                                               "[[1, 2], [3]]", '"x"', "{a = 1}", "", "=", "1e999", "0x10",
                                               "99999999999999999999", "2147483648", "jacobi"]),
                              st.text(max_size=12))


@MANY
@example(sets=["stop_time=" + "9" * 5000])
@example(sets=["gain.k=1" + "0" * 400])  # an int too large for a double
@given(sets=st.lists(st.tuples(assignment_keys, assignment_values).map("=".join) | st.text(max_size=15),
                     min_size=1, max_size=4))
def test_random_set_assignments_run_or_fail_with_a_scenario_error(tmp_path_factory, sets):
    outcome(SCENARIOS / "toy_loop.toml", sets, tmp_path_factory.mktemp("set"))


# -- plant parameters -----------------------------------------------------------------------------------
def reals(lo_exp: int = -12, hi_exp: int = 12):
    """Log-uniform magnitudes of either sign, and the edge cases."""
    magnitude = st.integers(lo_exp * 4, hi_exp * 4).map(lambda e: 10.0 ** (e / 4))
    return st.one_of(magnitude, magnitude.map(lambda x: -x),
                     st.sampled_from([0.0, -0.0, math.inf, -math.inf, math.nan, 1e308, 5e-324, 1, -1]),
                     st.floats(allow_nan=True, allow_infinity=True))


def vectors(n, elements=None):
    return st.lists(reals(-3, 3) if elements is None else elements, min_size=n, max_size=n)


wrong_types = st.one_of(st.text(max_size=5), st.booleans(), st.lists(st.integers(), max_size=2),
                        st.integers(min_value=-2**40, max_value=2**40))
PLANT_DEFAULTS = __import__("fmus.registry").registry.make_block("Plant").values
PLANT_SCALARS = ("m_L", "m_Q", "L", "g", "cable.k", "cable.c", "integrator.max_step", "quad[1].f", "quad[*].f",
                 "init.cable[1].l", "init.cable[*].l", "init.cable[2].dl", "init.load.v[3]")


@st.composite
def plant_settings(draw):
    """1 to 4 --set values for the plant: masses, inertias, attachment points, stiffness, damping,
    integrator settings, thrusts, initial cable state; sometimes the wrong type; and its stop time and step."""
    out = []
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["plausible", "plausible", "scalar", "scalar", "inertia", "inertia_entry",
                                     "attach", "order", "wrong", "rotation", "direction"]))
        if kind == "plausible":  # near the default, so that runs also complete
            name = draw(st.sampled_from(PLANT_SCALARS))
            value = PLANT_DEFAULTS[name.replace("*", "1")] * draw(st.floats(0.5, 2.0))
        elif kind == "scalar":
            name, value = draw(st.sampled_from(PLANT_SCALARS)), draw(reals())
        elif kind == "inertia":
            name = draw(st.sampled_from(["J_L", "J_Q"]))
            value = draw(st.lists(vectors(3, reals(-4, 2)), min_size=3, max_size=3))
        elif kind == "inertia_entry":
            i, k = draw(st.integers(1, 3)), draw(st.integers(1, 3))
            name, value = f"{draw(st.sampled_from(['J_L', 'J_Q']))}[{i},{k}]", draw(reals(-4, 2))
        elif kind == "attach":
            name, value = f"attach[{draw(st.integers(1, 4))}].r", draw(vectors(3))
        elif kind == "order":
            name, value = "integrator.order", draw(st.integers(-3, 7) | st.integers(-2**40, 2**40))
        elif kind == "rotation":
            name = draw(st.sampled_from(["init.load.R", "init.quad[2].R"]))
            value = draw(st.lists(vectors(3, reals(-2, 1)), min_size=3, max_size=3))
        elif kind == "direction":
            name, value = f"init.cable[{draw(st.integers(1, 4))}].q", draw(vectors(3, reals(-2, 1)))
        else:
            name, value = draw(st.sampled_from(PLANT_SCALARS + ("cable.tension_only", "J_L[1,1]"))), draw(wrong_types)
        out.append(f"plant.{name}={toml_value(value)}")
    step = draw(st.sampled_from([0.001, 0.0005, 0.002, 0.005, 0.01]))
    steps = draw(st.integers(1, 3))
    out += [f"instances.plant.step={step}", f"stop_time={step * steps:.6g}", f"record.interval={step}"]
    return out


SHORT = ["stop_time=0.002"]


@FUZZ
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # R^T R of a 1e12 'rotation'
@example(sets=["plant.cable.k=1e14"] + SHORT)  # sub-steps of 1.7e-8 s: it used to run for hours
@example(sets=["plant.m_Q=1e-9"] + SHORT)
@example(sets=["plant.m_L=1e-300"] + SHORT)
@example(sets=["plant.integrator.max_step=1e-12"] + SHORT)
@example(sets=["plant.integrator.order=4294967298"] + SHORT)  # the FMU saw 2 (C int), the block 2**32 + 2
@example(sets=["plant.m_L=1" + "0" * 400] + SHORT)
@example(sets=["plant.J_L=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]"] + SHORT)
@example(sets=["plant.attach[*].r=[0, 0, 0.1]"] + SHORT)
@example(sets=["plant.init.cable[*].l=-1"] + SHORT)
@given(sets=plant_settings())
def test_plant_parameters_run_or_fail_naming_the_parameter(tmp_path_factory, sets):
    out = tmp_path_factory.mktemp("plant")
    r = outcome(SCENARIOS / "plant_hover.toml", sets, out)
    if isinstance(r, ScenarioError) or r == "checked" or r.status == "ok":
        return
    m = FAILED_CALL.match(r.error)
    if m and m["type"] == "ParameterError":  # names the parameter, what is allowed, and where it was set
        assert re.search(r"parameter '[^']+': .*(must|at least|rank|allowed|only)", m["detail"]), r.error
        assert "[set by" in r.error or "[not set by the scenario" in r.error, r.error


# -- the Disturbance's CSV table -------------------------------------------------------------------------
disturbance = pytest.importorskip("components.control.disturbance")  # documented module path
CELLS = st.one_of(reals(-3, 3).map(repr), st.sampled_from(["", " ", "nan", "inf", "-inf", "1e999", "x", "1,2", '"1"',
                                                           "0x1p3", "1_000", "+1", ".5", "5.", "1e-400", "٣"]),
                  st.text(max_size=4))


@st.composite
def csv_tables(draw):
    header = list(disturbance.COLUMNS)
    edit = draw(st.sampled_from(["none", "none", "shuffle", "drop", "extra", "dup", "text"]))
    if edit == "shuffle":
        header = draw(st.permutations(header))
    elif edit == "drop":
        header.pop(draw(st.integers(0, 6)))
    elif edit == "extra":
        header.append(draw(st.sampled_from(["Fz", "time", ""])))
    elif edit == "dup":
        header[draw(st.integers(1, 6))] = "F1"
    elif edit == "text":
        header = draw(st.lists(st.text(max_size=4), max_size=8))
    lines = ["# fuzzed"] if draw(st.booleans()) else []
    lines.append(",".join(header))
    t = draw(st.floats(-5, 5))
    for _ in range(draw(st.integers(0, 6))):
        if draw(st.integers(0, 5)) == 0:  # a bad row
            row = draw(st.lists(CELLS, max_size=9))
        else:
            t += draw(st.sampled_from([0.5, 1.0, 0.0, -0.5, 1e-12]))
            row = [repr(t)] + [draw(CELLS) if draw(st.integers(0, 9)) == 0 else repr(draw(st.floats(-9, 9)))
                               for _ in header[1:]]
        lines.append(",".join(row))
        if draw(st.integers(0, 5)) == 0:
            lines.append(draw(st.sampled_from(["", "#", "   ", ",,,"])))
    return "\n".join(lines) + ("\n" if draw(st.booleans()) else "")


@FUZZ
@given(text=st.one_of(csv_tables(), st.text(max_size=80)), times=st.lists(st.floats(-10, 50), max_size=4))
def test_disturbance_tables_load_or_fail_naming_file_line_and_column(tmp_path_factory, text, times):
    path = tmp_path_factory.mktemp("csv") / "d.csv"
    path.write_text(text, encoding="utf-8")
    b = disturbance.Disturbance()
    b.set("profile", "table")
    b.set("table.file", str(path))
    with alarm():
        try:
            b.initialize(0.0)
        except components.errors.ParameterError as e:
            assert str(e).startswith(f"parameter 'table.file': {path}: "), str(e)
            assert re.search(r"line \d+|column|header|empty|no data|cannot be read", str(e)), str(e)
            return
        for t in sorted(times):  # then it always gives finite values
            b.step(t, 0.5)
            assert all(math.isfinite(b.get(k)) for k in ("dist.F[1]", "dist.F[2]", "dist.F[3]", "dist.M[1]",
                                                          "dist.M[2]", "dist.M[3]"))


def test_a_disturbance_table_through_the_master(tmp_path, scenario_file):
    """Once Disturbance is registered: a bad table fails the run naming the file; a good one runs."""
    from fmus.registry import FMUS
    if "Disturbance" not in FMUS:
        pytest.skip("Disturbance is not registered in fmus/registry.py yet")
    good, bad = tmp_path / "good.csv", tmp_path / "bad.csv"
    good.write_text("time,F1,F2,F3,M1,M2,M3\n0,0,0,0,0,0,0\n1,1,0,0,0,0,0\n")
    bad.write_text("time,F1,F2,F3,M1,M2,M3\n0,0,0,0,0,0,0\n0,1,0,0,0,0,0\n")
    for table, status in ((good, "ok"), (bad, "failed")):
        path = scenario_file(f"""
            stop_time = 0.01
            step = 0.005
            [instances.disturbance]
            model = "Disturbance"
            parameters = {{ profile = "table", "table.file" = {toml_string(str(table))} }}
            """, name=table.stem)
        r = outcome(path, (), tmp_path / table.stem)
        assert r.status == status, r.error
        if status == "failed":
            assert f"parameter 'table.file': {table}: line 3: its time does not follow line 2's" in r.error
