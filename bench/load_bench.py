"""LoadController.evaluate: wall time per call with kernel = numpy and kernel = native, in one run.

    .venv/bin/python -m bench.load_bench [--calls 2000] [--rounds 5]

The state is realistic: a reduced plant swinging (the plant tests' excited state) under the paper's
reference at t = 0.7 s, connected by name as a master would. Each figure is the median over
rounds x calls single evaluate() calls; the kernels take turns round by round so a slow phase of a
shared machine hits both. Prints the figures (no file written).
"""
from __future__ import annotations

import argparse
import statistics
import time

from components.control.load_block import LoadController
from components.control.reference import Reference
from components.plant.block import ReducedPlant

KERNELS = ("numpy", "native")


def controller(kernel: str) -> LoadController:
    plant, ref, ctrl = ReducedPlant(), Reference(), LoadController()
    plant.set("init.load.x[3]", 4.5)
    plant.set("init.load.Omega[1]", 0.3)
    plant.set("init.cable[2].omega[1]", 0.8)
    plant.initialize(0.0)
    ref.initialize(0.7)
    ctrl.set("kernel", kernel)
    for v in ctrl.interface.of("input"):
        ctrl.set(v.name, next(src.get(v.name) for src in (plant, ref) if v.name in src.interface))
    ctrl.initialize(0.0)
    return ctrl


def times(ctrl: LoadController, calls: int) -> list[float]:
    out, clock, evaluate = [], time.perf_counter, ctrl.evaluate
    for _ in range(calls):
        t = clock()
        evaluate()
        out.append(clock() - t)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    ctrls = {k: controller(k) for k in KERNELS}
    samples = {k: [] for k in KERNELS}
    for _ in range(a.rounds):
        for k in KERNELS:
            calls = a.calls if k == "native" else max(1, a.calls // 10)   # numpy is ~100x slower
            samples[k] += times(ctrls[k], calls)
    median = {k: statistics.median(v) * 1e6 for k, v in samples.items()}
    for k in KERNELS:
        print(f"{k:>6}: median {median[k]:8.1f} us per evaluate ({len(samples[k])} calls)")
    print(f"speed-up: {median['numpy'] / median['native']:.0f}x")


if __name__ == "__main__":
    main()
