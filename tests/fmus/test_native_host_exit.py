"""A Python process that loaded only native FMUs ends like any other: by returning from its script,
through the interpreter's own exit (no os._exit), with exit status 0 and nothing on stderr, in
20 of 20 runs; with every FMU's library still mapped at exit, so its exit-time code runs too."""
from __future__ import annotations

import sys
import time

from fmus.registry import FMUS

from support.native_hosts import native, run_many

RUNS = 20

# Two instances of each FMU, as a co-simulation has them: steps, a saved and restored state, then
# both freed; "a" unloads its handle on the library (FMPy's freeInstance), "b" keeps its own, so
# each library is still loaded when the interpreter exits.
SCRIPT = """
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

for unzipdir in sys.argv[1:]:
    md = read_model_description(unzipdir)
    pair = [FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name) for name in "ab"]
    for s in pair:
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        for k in range(10):
            s.doStep(k * 1e-3, 1e-3)
        state = s.getFMUstate()
        s.doStep(10e-3, 1e-3)
        s.setFMUstate(state)
        s.freeFMUstate(state)
        s.terminate()
    pair[0].freeInstance()
    pair[1].fmi2FreeInstance(pair[1].component)

with open("/proc/self/maps") as maps:
    print(len({line.split()[-1] for line in maps if "/binaries/linux64/" in line}))
"""


def test_a_process_that_loaded_native_fmus_exits_normally_20_of_20(native_fmus):
    folders = [str(native(native_fmus, name).unzipdir) for name in FMUS]
    started = time.perf_counter()
    results = run_many([sys.executable, "-c", SCRIPT, *folders], RUNS)
    took = time.perf_counter() - started
    clean = [r for r in results if r == (0, f"{len(folders)}\n", "")]
    print(f"\n{len(clean)} of {RUNS} processes exited with status 0 and an empty stderr, each having loaded "
          f"the {len(folders)} native FMUs, their libraries mapped at exit; {took:.1f} s")
    assert len(clean) == RUNS, [r for r in results if r not in clean][:3]
