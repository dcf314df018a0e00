"""The paper's gains, answered: k_x = k_v = k_R = k_Omega = 600 as the continuous-time loop they are for.

    python -m components.control.paper_gains [--stop 40] [--step 0.002] [--sampled]

The paper's theorem is about the load controller in continuous-time closed loop with the reduced
model, each quadrotor producing exactly the thrust vector asked of it. That loop, integrated by
RK4 at 2 ms with the law evaluated in every stage (ideal.IdealLoop with hold = False), from the
paper's start (the load at [1.5, 2.5, 2.5] m, level and at rest, cables vertical) on the paper's
trajectory, tracks with the per-axis MSE CONTINUOUS_MSE over 40 s, beside the paper's PAPER_MSE.
With the thrusts held over each step (--sampled, any sampled controller, as in co-simulation) it
diverges; docs/control.md has the measurements.

The loop runs in C (components/native/models/ideal_loop.c: the LoadController's kernel load_law.c,
the Reference's trajectory.c and the PlantReduced model's own dynamics, built into the build
cache on first use): 40 s take about a second, where the numpy IdealLoop takes minutes.
"""
from __future__ import annotations

import argparse
import ctypes
import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .load import GAIN_NAMES, LoadGains

PAPER_GAINS = {"k_x": 600.0, "k_v": 600.0, "k_R": 600.0, "k_Omega": 600.0}   # the others: the defaults
PAPER_START = (1.5, 2.5, 2.5)
PAPER_MSE = (0.036, 0.051, 0.086)          # the paper's Section VII table, nominal
CONTINUOUS_MSE = (0.02801, 0.03671, 0.07882)   # measured by this module with its defaults
STOP, STEP = 40.0, 2e-3
COMMAND = "python -m components.control.paper_gains"
PLANT = "PlantReduced"
MODELS = Path(__file__).resolve().parents[1] / "native" / "models"
LOOP_SOURCES = ("ideal_loop.c", "load_law.c", "trajectory.c")
MESSAGE_MAX = 2048                          # QL_MESSAGE_MAX


@dataclass(frozen=True)
class LoopRun:
    times: np.ndarray
    e_x: np.ndarray                          # (samples, 3): x - x_d at each step's start, and at the end
    error: str | None                        # None: ran to the end; else where and why it stopped

    @property
    def mse(self) -> np.ndarray:
        """The mean of the squared samples per axis, t0 and the end included (the paper's MSE)."""
        return np.mean(self.e_x ** 2, axis=0)


@functools.lru_cache(maxsize=1)
def _library() -> ctypes.CDLL:
    from fmus.native_build import cached_library, source_files
    sources = {f: b for f, b in source_files(PLANT).items() if f != "fmi2.c"}
    sources.update({name: (MODELS / name).read_bytes() for name in LOOP_SOURCES})
    units = [f for f in sources if f.endswith(".c") and f != "plant_reduced.c"]   # ideal_loop.c includes it
    lib = ctypes.CDLL(str(cached_library("ideal_loop", sources, units)))
    lib.ideal_loop_run.argtypes = ([ctypes.c_void_p] + [ctypes.c_double] * (len(GAIN_NAMES) + 2)
                                   + [ctypes.c_long, ctypes.c_int, ctypes.c_void_p, ctypes.c_char_p])
    lib.ideal_loop_run.restype = ctypes.c_int
    return lib


def plant_reals(start=PAPER_START) -> np.ndarray:
    """The PlantReduced model's Reals (fmus/layout.py order): its defaults, the load starting at `start`."""
    from fmus.layout import layout
    from fmus.registry import make_block
    block = make_block(PLANT)
    lay = layout(block.interface, block.n)
    reals = np.zeros(lay.count("Real"))
    for v in block.interface.variables:
        if v.type == "Real":
            reals[lay.slot(v.name)] = v.start
    for i, x in enumerate(start):
        reals[lay.slot(f"init.load.x[{i + 1}]")] = x
    return reals


def law_gains(gains: dict) -> LoadGains:
    """The LoadController's default gains with these ones."""
    for name in gains:
        if name not in GAIN_NAMES:
            raise ValueError(f"unknown gain {name!r}; gains: {', '.join(GAIN_NAMES)}")
    return LoadGains(**{k: float(v) for k, v in gains.items()})


def run_loop(stop: float = STOP, step: float = STEP, gains: dict | None = None, start=PAPER_START,
             sampled: bool = False) -> LoopRun:
    """The closed loop from t = 0 to `stop` in RK4 steps of `step`; sampled: u held over each step."""
    steps = round(stop / step)
    if not (step > 0 and steps >= 1 and abs(steps * step - stop) <= 1e-9 * stop):
        raise ValueError(f"stop ({stop} s) must be a whole number of steps ({step} s)")
    reals = np.ascontiguousarray(plant_reals(start), dtype=float)
    k = law_gains({**PAPER_GAINS, **(gains or {})})
    e_x = np.full((steps + 1, 3), np.nan)
    message = ctypes.create_string_buffer(MESSAGE_MAX)
    # ideal_loop_run's gain arguments are LoadGains' fields, in their order
    rc = _library().ideal_loop_run(reals.ctypes.data, *(getattr(k, name) for name in GAIN_NAMES), 0.0, step, steps,
                                   int(sampled), e_x.ctypes.data, message)
    done = int(np.argmax(np.isnan(e_x[:, 0]))) if rc else steps + 1
    return LoopRun(np.arange(done) * step, e_x[:done], message.value.decode() if rc else None)


def report(run: LoopRun, sampled: bool, step: float) -> str:
    how = "thrusts held over each step" if sampled else "the law evaluated in every RK4 stage"
    lines = [f"paper's gains (k_x = k_v = k_R = k_Omega = 600), reduced model, ideal thrust, {how}, "
             f"RK4 at {step * 1e3:g} ms, from {list(PAPER_START)} m on the paper's trajectory"]
    if run.error:
        return "\n".join(lines + [f"stopped: {run.error}"])
    lines.append(f"{'axis':<6} {'MSE':>9} {'paper':>7} {'ratio':>6}   over {run.times[-1]:g} s")
    for axis, mse, paper in zip("xyz", run.mse, PAPER_MSE):
        lines.append(f"{axis:<6} {mse:>9.4g} {paper:>7.4g} {mse / paper:>6.2f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=STOP, help=f"simulated seconds (default {STOP:g})")
    ap.add_argument("--step", type=float, default=STEP, help=f"RK4 step in seconds (default {STEP:g})")
    ap.add_argument("--sampled", action="store_true", help="hold the thrusts over each step (a sampled controller)")
    args = ap.parse_args(argv)
    run = run_loop(args.stop, args.step, sampled=args.sampled)
    print(report(run, args.sampled, args.step))
    return 0 if run.error is None else 1


if __name__ == "__main__":
    raise SystemExit(main())
