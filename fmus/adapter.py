"""FMI 2.0 co-simulation face of a Block, on pythonfmu's Fmi2Slave: mapping only, no physics.

fmus/python_build.py copies this module, and the fmus modules it imports (description.py: the
modelDescription; state_codec.py: FMU states as JSON), next to a private copy of `components` inside
each FMU, and the generated entry module subclasses `BlockSlave` with a `make_block()`. Keep it free of module-level
mutable state: every FMU built from the same source shares this module in a host process.

How pythonfmu 0.7.0's C++ wrapper turns Python outcomes into FMI statuses (measured):
- a method returns normally -> fmi2OK; `do_step` returning False -> fmi2Discard;
- a method raises -> fmi2Fatal, logged with the exception's repr. There is no way to fmi2Error.
So `do_step` logs and returns False (the master sees Discard and can roll back or stop), while
errors in set/get, initialisation and FMU-state calls raise (Fatal), through `_guarded`, which
also works around the wrapper's reference-count bug (see `BlockSlave._fail`).
"""
from __future__ import annotations

import copy
import ctypes
import functools
import json
import math
import uuid
from pathlib import Path
from xml.etree.ElementTree import Element

from pythonfmu import Fmi2Slave
from pythonfmu import __version__ as PYTHONFMU_VERSION
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

from .description import START_VALUES, model_description
from .state_codec import decode, encode

_SCALAR = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output}


class _VariableTable(dict):
    """pythonfmu's `vars`, with an error that names the model for an unknown value reference."""

    def __init__(self, model: str):
        super().__init__()
        self.model = model

    def __missing__(self, vr):
        raise KeyError(f"{self.model}: no variable has value reference {vr}")


def _lazy(make):
    """A function that builds the real one on its first call (a writer of outputs raises when built)."""
    made = []

    def call(*args):
        if not made:
            made.append(make())
        return made[0](*args)
    return call


def _guarded(method):
    """Make a C++-facing method fail through BlockSlave._fail."""
    @functools.wraps(method)
    def call(self, *args):
        try:
            return method(self, *args)
        except Exception as e:
            self._fail(method.__name__, e)
    return call


class BlockSlave(Fmi2Slave):
    """Generated subclasses define `make_block()`; the class name is the model identifier."""

    def make_block(self):
        raise NotImplementedError

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.block = self.make_block()
        iface = self.block.interface
        self.description = iface.description
        # Deterministic: the generated module's name carries a hash of everything the FMU contains.
        self.guid = uuid.uuid5(uuid.NAMESPACE_URL, f"quadload:{type(self).__module__}")
        self.vars = _VariableTable(self.modelName)
        self.start_time = 0.0
        self.failed = False
        self.initializing = False  # in Initialization Mode
        self._initial = None  # then: the block as exitInitializationMode would make it (None: not yet)
        for v in iface.variables:
            self.register_variable(self._scalar(v), nested=False)
        # value reference -> name of the Real variables, for get_real/set_real without per-variable
        # Python callbacks (vrs are the interface's order, as model_description numbers them)
        self._real = {vr: v.name for vr, v in enumerate(iface.variables) if v.type == "Real"}
        self._accessors = {}  # tuple of value references -> (block reader, writer)
        for name, value in own_start_values(self.resources).items():
            self.block.set(name, value)

    def _scalar(self, v):
        if v.causality == "parameter":
            variability = Fmi2Variability.fixed
        else:
            variability = Fmi2Variability.continuous if v.type == "Real" else Fmi2Variability.discrete
        name = v.name
        get = self._initial_value if v.causality == "output" else self.block.get
        return _SCALAR[v.type](
            name, causality=_CAUSALITY[v.causality], variability=variability, description=v.description,
            getter=lambda: get(name), setter=lambda x: self._set(name, x))

    def _set(self, name, x):
        self._initial = None  # a new value: recompute on the next get in Initialization Mode
        self.block.set(name, x)

    def _initial_value(self, name):
        # FMI 2.0 4.2.4: in Initialization Mode an output is calculated from the values set so far.
        # The block computes only in initialize(), so compute on a copy; masters such as libcosim
        # read outputs here to propagate initial values through feedthrough instances.
        if not self.initializing:
            return self.block.get(name)
        if self._initial is None:
            self._initial = copy.deepcopy(self.block)
            self._initial.initialize(self.start_time)
        return self._initial.get(name)

    # -- errors ----------------------------------------------------------------------------
    def error(self, msg: str):
        self.log(_printf_safe(msg), Fmi2Status.error)

    def _fail(self, where: str, exc: Exception):
        msg = f"{self.modelName}.{where} failed: {type(exc).__name__}: {exc}"
        self.error(msg)  # the wrapper flushes the log queue before it reports the exception
        # pythonfmu 0.7.0's handle_py_exception calls cleanPyObject(), which drops one reference
        # each to the class, the instance and its log queue without forgetting the pointers: the
        # instance would be freed while still in use (a segfault at a later call or at
        # fmi2FreeInstance). Pay those references in advance; if a later pythonfmu stops
        # dropping them, this leaks three references per error, nothing worse.
        for obj in (type(self), self, self.log_queue):
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
        raise RuntimeError(_printf_safe(msg)) from exc

    # -- values: pythonfmu's own methods, guarded; Reals outside Initialization Mode by name ------
    get_integer, get_boolean, get_string = map(
        _guarded, (Fmi2Slave.get_integer, Fmi2Slave.get_boolean, Fmi2Slave.get_string))
    set_integer, set_boolean, set_string = map(
        _guarded, (Fmi2Slave.set_integer, Fmi2Slave.set_boolean, Fmi2Slave.set_string))

    @_guarded
    def get_real(self, vrs):
        # what pythonfmu's get_real does through each variable's getter, without the callbacks; an
        # unknown or non-Real reference, or Initialization Mode, takes pythonfmu's path (its errors)
        if self.initializing:
            return Fmi2Slave.get_real(self, vrs)
        access = self._access(vrs)
        return Fmi2Slave.get_real(self, vrs) if access is None else list(map(float, access[0]()))

    @_guarded
    def set_real(self, vrs, values):
        access = self._access(vrs)
        if access is None:
            return Fmi2Slave.set_real(self, vrs, values)
        self._initial = None
        access[1](values)

    ACCESS_CACHE = 64   # distinct value-reference lists remembered (a master uses a few, the same each step)

    def _access(self, vrs):
        """(reader, writer) of the block for these Real value references, None if one is not a Real."""
        key = tuple(vrs)
        access = self._accessors.get(key)
        if access is None:
            real = self._real
            if not all(vr in real for vr in key):
                return None
            names, block = [real[vr] for vr in key], self.block
            # no reference back to self: a cycle would keep this instance alive past fmi2FreeInstance,
            # to be collected at interpreter exit after pythonfmu's teardown (a heap corruption abort)
            access = (block.reader(names), _lazy(lambda: block.writer(names)))
            if len(self._accessors) < self.ACCESS_CACHE:
                self._accessors[key] = access
        return access

    # -- life cycle ----------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.start_time = float(start_time)

    def enter_initialization_mode(self):
        self.initializing = True

    @_guarded
    def exit_initialization_mode(self):
        self.initializing, self._initial = False, None
        self.block.initialize(self.start_time)
        self._forward_warnings()

    def _forward_warnings(self):
        for text in self.block.drain_warnings():
            self.log(_printf_safe(text), Fmi2Status.warning)

    terminated = False  # after fmi2Terminate only getting values and freeing are allowed

    def terminate(self):
        self.terminated = True

    def do_step(self, current_time, step_size):
        if self.failed:
            self.error(f"{self.modelName}: do_step after a failed step; restore a state or reset first")
            return False
        if self.terminated or not (step_size > 0 and math.isfinite(step_size) and math.isfinite(current_time)):
            why = "after fmi2Terminate" if self.terminated else "needs a finite time and a finite step size > 0"
            self.error(f"{self.modelName}: do_step(t={current_time!r}, h={step_size!r}) {why}")
            return False
        try:
            self.block.step(current_time, step_size)
            self._forward_warnings()
            return True
        except Exception as e:
            self.failed = self.block.initialized  # else nothing ran (a calling-sequence error)
            self.error(f"{self.modelName}.do_step(t={current_time!r}, h={step_size!r}) failed: "
                       f"{type(e).__name__}: {e}")
            return False

    # -- FMU state: JSON-able structures, also in memory, so serialising is json.dumps ----------
    @_guarded
    def _get_fmu_state(self):
        return {"block": encode(self.block.get_state()), "start_time": self.start_time, "failed": self.failed}

    @_guarded
    def _set_fmu_state(self, state):
        if "unreadable" in state:
            raise ValueError(f"serialized FMU state is not valid: {state['unreadable']}")
        self.block.set_state(decode(state["block"]))
        self.start_time = state["start_time"]
        self.failed = state["failed"]

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        # called on the class, so it cannot report; _set_fmu_state does
        try:
            return json.loads(data.decode("utf-8"))
        except ValueError as e:
            return {"unreadable": str(e)}

    # -- modelDescription.xml ----------------------------------------------------------
    def to_xml(self, model_options=None) -> Element:
        return model_description(self.block.interface, self.modelName, str(self.guid), self.log_categories,
                                 f"quadload fmus (PythonFMU {PYTHONFMU_VERSION})", needs_execution_tool=True)


def own_start_values(resources) -> dict:
    """The start values in resources/start_values.json; {} if there is none."""
    try:
        return json.loads((Path(resources) / START_VALUES).read_text(encoding="utf-8"))
    except (TypeError, FileNotFoundError):
        return {}


def _printf_safe(msg: str) -> str:
    # pythonfmu hands the text to the host's logger as its printf format string
    return msg.replace("%", "%%")

