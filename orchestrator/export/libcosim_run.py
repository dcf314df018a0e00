"""Run an exported OspSystemStructure.xml or .ssp in libcosim (libcosimpy), sampled like our recorder.

    run(config, ["plant.load.x[1]", ...], stop=2.0, interval=0.01) -> {"time": array, name: array}

Rows at start + k * interval and at stop, as in results.csv: an output shows its value at the
instance's latest communication point <= t, an input the value of the instance's step that
covers t (FMI holds inputs over a step; at a communication point, the step that ends there).
libcosim's time-series observer keeps a sample per instance step, of Real and Integer variables
only (so Booleans and Strings cannot be observed).
Times cross libcosimpy as integer nanoseconds: a float step size is truncated (0.1 -> 0, a crash).
"""
from __future__ import annotations

from ctypes import POINTER, c_double, c_int, c_int64, c_size_t, c_uint32
from pathlib import Path

import numpy as np

from ..timebase import to_ticks

CHUNK = 4096  # samples fetched per call


def _execution(config: Path):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)  # its default, debug, logs every FMI call
    if config.is_dir():
        config = config / "OspSystemStructure.xml"
    if config.suffix == ".ssp":
        return CosimExecution.from_ssp_file(str(config))
    return CosimExecution.from_osp_config_file(str(config))


def _samples(observer, index: int, ref: int, integer: bool, chunk: int = CHUNK) -> tuple[np.ndarray, np.ndarray]:
    """(times in ns, values) of every sample of one variable, `chunk` per call (each call searches
    the buffer from its start: one call for all is fastest). libcosimpy's own reader drops the
    last sample whenever the one at step 0 is included, so call libcosimc directly."""
    from libcosimpy._internal import libcosimc, wrap_function
    from libcosimpy.CosimObserver import CosimObserver

    ctype = c_int if integer else c_double
    get = wrap_function(lib=libcosimc(), funcname=f"cosim_observer_slave_get_{'integer' if integer else 'real'}_samples",
                        argtypes=[POINTER(CosimObserver), c_int, c_uint32, c_int64, c_size_t, ctype * chunk,
                                  c_int64 * chunk, c_int64 * chunk], restype=c_int64)
    times, values, start = [], [], 0
    v, steps, t = (ctype * chunk)(), (c_int64 * chunk)(), (c_int64 * chunk)()
    while True:
        n = get(observer.ptr(), index, ref, start, chunk, v, steps, t)
        if n < 0:
            raise RuntimeError(f"libcosim: cannot read samples of variable {ref} of simulator {index}")
        times.append(np.ctypeslib.as_array(t)[:n].copy())
        values.append(np.ctypeslib.as_array(v)[:n].astype(int if integer else float))
        if n < chunk:
            return np.concatenate(times), np.concatenate(values)
        start = steps[n - 1] + 1


def run(config, variables, stop: float, interval: float, start: float = 0.0, steps: int | None = None) -> dict[str, np.ndarray]:
    """Run `config` (OspSystemStructure.xml, its folder, or a .ssp) from `start` to `stop` seconds,
    observing `variables` ("instance.variable"); arrays sampled every `interval` s and at stop.
    steps: the most steps an instance takes, so the observer keeps every sample (libcosim's own
    buffer keeps the latest 10000 per variable and drops the older ones)."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver

    execution = _execution(Path(config))
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    described = {}
    for name, i in index.items():
        for v in execution.slave_variables(i):
            described[f"{name}.{v.name.decode()}"] = (i, v.reference, CosimVariableType(v.type), v.causality)
    observer = CosimObserver.create_time_series(steps + 1 if steps is not None else None)
    execution.add_observer(observer)
    watched = []
    for name in variables:
        if name not in described:
            raise ValueError(f"libcosim: no variable {name!r} (instances: {', '.join(index)})")
        i, ref, kind, causality = described[name]
        if kind not in (CosimVariableType.REAL, CosimVariableType.INTEGER):
            raise ValueError(f"libcosim: {name} is {kind.name}; its time-series observer records Real and Integer only")
        observer.start_time_series(i, ref, kind)
        watched.append((name, i, ref, kind == CosimVariableType.INTEGER,
                        causality == CosimVariableCausality.INPUT.value))
    t0, t1, dt = to_ticks(start), to_ticks(stop), to_ticks(interval)
    if not execution.simulate_until(t1):
        from libcosimpy._internal import get_last_error_message
        raise RuntimeError(f"libcosim: the run stopped at t = {execution.status().current_time / 1e9} s: "
                           f"{get_last_error_message()}")
    rows = np.unique(np.append(np.arange(t0, t1, dt, dtype=np.int64), t1))
    out = {"time": rows / 1e9}
    for name, i, ref, integer, is_input in watched:
        times, values = _samples(observer, i, ref, integer, max(CHUNK, (steps or 0) + 2))
        if len(times) == 0 or times[0] > t0:
            raise RuntimeError(f"libcosim: the samples of {name} from t = {start} s are no longer in its observer's "
                               f"buffer; give run() the number of steps")
        # outputs: latest sample at or before t; inputs: the sample that ends the step covering t
        k = np.searchsorted(times, rows, side="left") if is_input else np.searchsorted(times, rows, side="right") - 1
        out[name] = values[np.clip(k, 0, len(values) - 1)]
    return out
