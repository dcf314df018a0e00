"""Whole-run benchmarks, every ratio measured in this one run, every figure a median of repeats.

    .venv/bin/python -m bench.run            # 5 repeats, 4 s of simulated time per run (~10 min)
    .venv/bin/python -m bench.run --quick    # 3 repeats, 1 s per run (~3 min)
    .venv/bin/python -m bench.run --only runtime kernels ...   # some sections only

Writes bench/results/<section>.json and the "Whole runs" section of docs/benchmarks.md (the "Plant
alone" section is bench/plant_bench.py's). Sections:
  runtime    paper_nominal and multirate_default, their own 40 s, each run a whole process: real-time
             factor on the direct, fmu and libcosim backends, fmu over direct, and each against the
             floor (the models' own fmi2DoStep time in the same runs)
  kernels    the native (compiled C) models against the numpy reference implementations, same run
  master     our master over libcosim (libcosimpy) on the same FMUs, rates and coupling (Jacobi)
  stiffness  wall time at plant cable.eps = 0.001 over cable.eps = 0.1
  size       paper_nominal with --set quadrotors=N, N = 3 .. 8, both backends: wall time per step
             against N, and the fitted exponent of N
  sweep      cases per minute on 1 and 2 processes (orchestrator.study.sweep_run.run_sweep), parallel efficiency
  profile    cProfile of paper_nominal: top ten functions by cumulative and by own time
  native     native (C) FMUs against the python flavour (pythonfmu), both built here: Plant.fmu in FMPy
             per 2 ms step and its fmi2Instantiate; paper_nominal's own 40 s through the native FMUs
             (real-time factor) and on the direct backend
Runs other than runtime's are shortened with --set stop_time=...; their wall time is that of the
whole run_scenario call (instantiation, initialisation, stepping, CSV).
Runs compared in one ratio are interleaved (a, b, a, b, ...) so slow phases of a shared machine hit both.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fmus.registry import QUADROTOR_MODELS, QUADROTORS, model_name

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
RESULTS = ROOT / "bench" / "results"
DOC = ROOT / "docs" / "benchmarks.md"
SECTION = "## Whole runs"
SIZES = tuple(QUADROTORS)
SECTIONS = ("runtime", "kernels", "master", "stiffness", "size", "sweep", "profile", "native")
TARGETS = {"rtf": {"direct": 25.0, "fmu": 20.0, "libcosim": 25.0}, "fmi": 1.15, "master": 1.10, "stiffness": 2.0,
           "size_exponent": 1.0, "efficiency": 0.85}


# -- measuring ----------------------------------------------------------------------------------
def run_once(scenario, sets, backend, fmu_dir, tmp: Path) -> dict:
    """One run_scenario call: wall time, and the per-instance stepping times it reports."""
    from orchestrator.run import run_scenario
    with tempfile.TemporaryDirectory(dir=tmp) as out:
        t0 = time.perf_counter()
        r = run_scenario(scenario, Path(out), list(sets), backend, fmu_dir)
        wall = time.perf_counter() - t0
    if r.status != "ok":
        raise RuntimeError(f"{scenario} {sets} ({backend}) failed: {r.error}")
    metrics = r.summary["metrics"]
    return {"wall": wall, "final_time": metrics["final_time"], "base_steps": metrics["base_steps"],
            "step_wall": r.timings["steps"]}


def interleaved(cases: dict, repeats: int) -> dict:
    """cases: label -> zero-argument callable returning a wall time or a run_once dict.
    All cases run once per round, `repeats` rounds; label -> {median, walls, last}."""
    walls = {k: [] for k in cases}
    last = {}
    for _ in range(repeats):
        for k, fn in cases.items():
            r = fn()
            last[k] = r
            walls[k].append(r["wall"] if isinstance(r, dict) else r)
    return {k: {"median": statistics.median(w), "walls": [round(x, 4) for x in w], "last": last[k]}
            for k, w in walls.items()}


# -- sections -----------------------------------------------------------------------------------
RUNTIME_CASES = (  # (scenario, --set items, backends): libcosim's master is Jacobi only
    ("paper_nominal", [], ("direct", "fmu")),
    ("multirate_default", [], ("direct", "fmu")),
    ("multirate_default", ["coupling=jacobi"], ("direct", "fmu", "libcosim")),
)


def whole_process(scenario: Path, sets: list[str], backend: str) -> dict:
    """One `python -m bench.whole_run` process: its wall time from start to exit, the simulated time it
    reached, and its floor: the seconds the models spent inside fmi2DoStep (timed by the master's C loop)."""
    cmd = [sys.executable, "-m", "bench.whole_run", str(scenario), backend, *sets]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    lines = r.stdout.strip().splitlines()
    if r.returncode or not lines:
        raise RuntimeError(f"{scenario.name} {sets} ({backend}) failed: {lines[-1] if lines else r.stderr[-2000:]}")
    out = json.loads(lines[-1])
    return {"wall": wall, "final_time": out["final_time"], "floor": sum(out["timings"]["steps"].values()) or None}


def runtime(args, tmp) -> dict:
    """The scenarios' own 40 s, each run a whole process with the FMUs already built: real-time factor
    per backend, fmu over direct, and each against the floor measured in the same runs."""
    rows = []
    for name, sets, backends in RUNTIME_CASES:
        path = SCENARIOS / f"{name}.toml"
        for b in backends:  # builds what is missing, and warms the caches: untimed
            whole_process(path, sets + ["stop_time=0.1"], b)
        res = interleaved({b: (lambda b=b: whole_process(path, sets, b)) for b in backends}, args.repeats)
        floors = [f for r in res.values() for f in [r["last"]["floor"]] if f]
        floor_s = statistics.median(floors)   # the same steps whatever the backend
        sim = res["direct"]["last"]["final_time"]
        for b, r in res.items():
            rows.append({"scenario": name, "set": sets, "backend": b, "sim_time_s": sim, "wall_s": r["median"],
                         "walls": r["walls"], "rtf": sim / r["median"], "floor_s": floor_s,
                         "of_floor": floor_s / r["median"], "target_rtf": TARGETS["rtf"][b]})
    pairs = {}
    for r in rows:
        pairs.setdefault((r["scenario"], tuple(r["set"])), {})[r["backend"]] = r["wall_s"]
    fmi = [{"scenario": k[0], "set": list(k[1]), "ratio": v["fmu"] / v["direct"]} for k, v in pairs.items()]
    return {"repeats": args.repeats, "rows": rows, "fmi": fmi, "target_fmi": TARGETS["fmi"]}


def numpy_kernels(scenario: Path) -> list[str]:
    """--set items that give every instance of `scenario` with a `kernel` parameter the numpy one."""
    import tomllib

    from fmus.registry import make_block
    instances = tomllib.loads(scenario.read_text())["instances"]
    return [f"{name}.kernel=numpy" for name, spec in instances.items()
            if "kernel" in make_block(spec["model"]).interface]


def kernels(args, tmp) -> dict:
    """The same runs with the native kernels (the default) and with every block on its numpy one."""
    rows = []
    for name in ("paper_nominal", "multirate_default"):
        path = SCENARIOS / f"{name}.toml"
        sets = [f"stop_time={args.sim_time}"]
        slow = sets + numpy_kernels(path)
        res = interleaved({k: (lambda s=s: run_once(path, s, "direct", args.fmus, tmp))
                           for k, s in (("native", sets), ("numpy", slow))}, args.repeats)
        steps = {k: r["last"]["step_wall"] for k, r in res.items()}
        rows.append({"scenario": name, "backend": "direct", "set_numpy": slow[1:],
                     "native_s": res["native"]["median"], "numpy_s": res["numpy"]["median"],
                     "speedup": res["numpy"]["median"] / res["native"]["median"], "step_wall_last": steps})
    return {"sim_time_s": args.sim_time, "repeats": args.repeats, "rows": rows}


def master(args, tmp) -> dict:
    """paper_nominal under Jacobi coupling (libcosim's algorithm) at 0.5 ms: at 2 ms it diverges in
    both masters (docs/export.md); 0.5 ms is stable. Same exported system, same recorded variables."""
    from orchestrator.export import export_scenario
    from orchestrator.export.libcosim_run import run as run_libcosim
    from orchestrator.timebase import to_seconds
    sim = args.sim_time / 2  # 4x the steps of paper_nominal per simulated second
    sets = ["coupling=jacobi", "step=0.0005", f"stop_time={sim}"]
    scenario = SCENARIOS / "paper_nominal.toml"
    export = export_scenario(scenario, tmp / "export", sets, args.fmus)
    sc = export.structure.scenario
    names = [f"{i}.{v}" for i, v in export.structure.record]

    def theirs():
        t0 = time.perf_counter()
        run_libcosim(export.osp, names, to_seconds(sc.stop), to_seconds(sc.record_interval), to_seconds(sc.start))
        return time.perf_counter() - t0

    res = interleaved({"ours": lambda: run_once(scenario, sets, "fmu", args.fmus, tmp), "libcosim": theirs}, args.repeats)
    return {"scenario": "paper_nominal", "set": sets, "repeats": args.repeats, "ours_s": res["ours"]["median"],
            "libcosim_s": res["libcosim"]["median"], "ratio": res["ours"]["median"] / res["libcosim"]["median"],
            "walls": {k: v["walls"] for k, v in res.items()}, "target": TARGETS["master"]}


def stiffness(args, tmp) -> dict:
    """The plant alone (plant_hover: constant thrusts, no controller) at two eps: the closed loop
    of paper_nominal diverges at eps = 0.1 (k = 100 N/m, measured at t = 0.73 s), and the
    controllers' cost does not depend on eps."""
    cases = {eps: (lambda e=eps: run_once(SCENARIOS / "plant_hover.toml", [f"stop_time={args.sim_time}",
                                                                           f"plant.cable.eps={e}"], "direct", args.fmus, tmp))
             for eps in (0.001, 0.1)}
    res = interleaved(cases, args.repeats)
    return {"scenario": "plant_hover", "backend": "direct", "sim_time_s": args.sim_time, "repeats": args.repeats,
            "wall_s": {str(e): r["median"] for e, r in res.items()},
            "ratio": res[0.001]["median"] / res[0.1]["median"], "target": TARGETS["stiffness"]}


def size(args, tmp) -> dict:
    """paper_nominal as a user runs it for N quadrotors (`--set quadrotors=N`), through the FMUs in
    --fmus (the models for N built there first if missing, as `python -m fmus.build --quadrotors N`
    does) and on the direct backend; wall time per base step against N."""
    from fmus.build import build_one
    scenario = SCENARIOS / "paper_nominal.toml"
    for name in (model_name(base, n) for n in SIZES for base in QUADROTOR_MODELS):
        if not (args.fmus / f"{name}.fmu").is_file():
            build_one(name, args.fmus)
    backends = ("fmu", "direct")
    for n in SIZES:   # untimed: every library loaded, the direct backend's build cache filled
        for b in backends:
            run_once(scenario, [f"quadrotors={n}", "stop_time=0.1"], b, args.fmus, tmp)
    res = interleaved({(n, b): (lambda n=n, b=b: run_once(scenario, [f"quadrotors={n}", f"stop_time={args.sim_time}"],
                                                          b, args.fmus, tmp)) for n in SIZES for b in backends},
                      args.repeats)
    out = {"scenario": "paper_nominal", "sim_time_s": args.sim_time, "repeats": args.repeats,
           "target_exponent": TARGETS["size_exponent"], "backends": {}}
    for b in backends:
        per_step = [res[(n, b)]["median"] / res[(n, b)]["last"]["base_steps"] for n in SIZES]
        parts = {}
        for n in SIZES:
            sw = res[(n, b)]["last"]["step_wall"]
            parts[str(n)] = {"plant": sw["plant"], "ctrl": sw["ctrl"], "ref": sw["ref"],
                             "att": sum(v for k, v in sw.items() if k.startswith("att"))}
        out["backends"][b] = {
            "wall_s": {str(n): res[(n, b)]["median"] for n in SIZES},
            "walls": {str(n): res[(n, b)]["walls"] for n in SIZES},
            "per_step_ms": {str(n): 1e3 * w for n, w in zip(SIZES, per_step)},
            "exponent": float(np.polyfit(np.log(SIZES), np.log(per_step), 1)[0]),
            "step_wall_last": parts}
    return out


SWEEP = """# generated by bench/run.py: {cases} cases of paper_nominal (load-controller gain k_x)
description = "bench: sweep throughput"
base = "{base}"
backend = "direct"
[set]
stop_time = {stop}
[grid]
"ctrl.k_x" = [{values}]
"""


def sweep(args, tmp) -> dict:
    """Cases per minute through orchestrator.study.sweep_run.run_sweep on 1 and 2 worker processes,
    each measurement in a fresh output folder (so no finished case is reused)."""
    from orchestrator.study.sweep import load_sweep
    from orchestrator.study.sweep_run import run_sweep
    cases = 4
    # k_x = 19..22: around k_x = 23 the abrupt 3.4 m start drives cables into compression and the loop
    # amplifies round-off by ~1e5 per 0.1 s, so whether a case diverges depends on the last bit.
    path = tmp / "bench_sweep.toml"
    # the scenario's own 40 s (what a study runs; --quick: --sim-time): with the 1 s cases a 4 s run
    # now takes, each worker's start-up (interpreter, imports, compiled kernels) is most of the measure
    stop = args.sim_time if args.quick else 40.0
    path.write_text(SWEEP.format(cases=cases, base=SCENARIOS / "paper_nominal.toml", stop=stop,
                                 values=", ".join(f"{19.0 + i}" for i in range(cases))))
    sw = load_sweep(path)
    count = [0]

    def timed(workers):
        count[0] += 1
        t0 = time.perf_counter()
        results = run_sweep(sw, tmp / f"sweep_{count[0]}", workers=workers, fmu_dir=args.fmus)
        wall = time.perf_counter() - t0
        bad = [r for r in results if r.status != "ok"]
        if bad:
            raise RuntimeError(f"sweep case failed: {bad[0]}")
        return wall

    repeats = (args.repeats + 1) // 2
    res = interleaved({1: lambda: timed(1), 2: lambda: timed(2)}, repeats)
    per_minute = {str(w): 60.0 * cases / r["median"] for w, r in res.items()}
    return {"measured": True, "cases": cases, "sim_time_s": stop, "backend": "direct", "repeats": repeats,
            "walls": {str(w): r["walls"] for w, r in res.items()},
            "wall_s": {str(w): r["median"] for w, r in res.items()},
            "per_minute": per_minute, "efficiency": per_minute["2"] / (2 * per_minute["1"]),
            "target_efficiency": TARGETS["efficiency"]}


def profile(args, tmp) -> dict:
    from orchestrator.run import run_scenario
    sim = min(args.sim_time, 2.0)
    prof = cProfile.Profile()
    with tempfile.TemporaryDirectory(dir=tmp) as out:
        prof.enable()
        run_scenario(SCENARIOS / "paper_nominal.toml", Path(out), [f"stop_time={sim}"], "direct", args.fmus)
        prof.disable()
    stats = pstats.Stats(prof, stream=io.StringIO())
    total = max(v[3] for v in stats.stats.values())

    def where(key):
        file, line, fn = key
        p = Path(file)
        try:
            file = str(p.resolve().relative_to(ROOT))
        except ValueError:
            file = p.name if file.startswith("/") else file
        return f"{file}:{line}({fn})"

    def top(index, within=""):
        rows = [kv for kv in stats.stats.items() if where(kv[0]).startswith(within)]
        rows = sorted(rows, key=lambda kv: kv[1][index], reverse=True)[:10]
        return [{"function": where(k), "calls": v[1], "own_s": round(v[2], 4), "cumulative_s": round(v[3], 4)}
                for k, v in rows]

    return {"scenario": "paper_nominal", "backend": "direct", "sim_time_s": sim, "profiled_wall_s": round(total, 3),
            "by_cumulative": top(3, "components/"), "by_own": top(2)}


FLAVOURS = ("native", "python")
NATIVE_SCENARIO_MODELS = ("Plant", "Reference", "LoadController", "AttitudeController")  # paper_nominal's


class PlantHost:
    """Plant.fmu of one flavour in FMPy (fmpy.fmi2.FMU2Slave), extracted once: per round a fresh
    instance (fmi2Instantiate timed), initialised, then `steps` steps of 2 ms, each setting the four
    thrusts and getting every output, on value-reference and value arrays built once (as the fmu
    backend does)."""
    STEP = 0.002

    def __init__(self, fmu: Path, unzipdir: Path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import fmi2Real, fmi2ValueReference
        self.md = read_model_description(fmu)
        self.unzipdir = extract(fmu, unzipdir=unzipdir)
        by_name = {v.name: v for v in self.md.modelVariables}
        start = {k: float(by_name[k].start) for k in ("m_L", "m_Q", "g")}
        self.thrust = start["m_L"] * start["g"] / 4 + start["m_Q"] * start["g"]  # hover, level quadrotors
        self.inputs = [by_name[f"quad[{j}].f"].valueReference for j in range(1, 5)]
        self.outputs = [v.valueReference for v in self.md.modelVariables if v.causality == "output"]
        self.output_names = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self._in = (fmi2ValueReference * 4)(*self.inputs)
        self._in_values = fmi2Real * 4
        self._out = (fmi2ValueReference * len(self.outputs))(*self.outputs)
        self._out_values = (fmi2Real * len(self.outputs))()

    def round(self, steps: int) -> dict:
        from fmpy.fmi2 import FMU2Slave
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="plant")
        t0 = time.perf_counter()
        fmu.instantiate()
        instantiate = time.perf_counter() - t0
        try:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            comp, set_real, get_real, do_step = fmu.component, fmu.fmi2SetReal, fmu.fmi2GetReal, fmu.fmi2DoStep
            vin, vout, n_out, out, array = self._in, self._out, len(self.outputs), self._out_values, self._in_values
            thrusts, h, values = [self.thrust] * 4, self.STEP, None
            t0 = time.perf_counter()
            for k in range(steps):
                set_real(comp, vin, 4, array(*thrusts))
                do_step(comp, k * h, h, 1)
                get_real(comp, vout, n_out, out)
                values = out[:]
            per_step = (time.perf_counter() - t0) / steps
            fmu.terminate()
        finally:
            fmu.freeInstance()   # also unloads the library
        return {"per_step_s": per_step, "instantiate_s": instantiate, "outputs": values}

    def timed(self, steps: int) -> dict:
        """round(), with its per-step time in microseconds as `wall` (what interleaved() collects)."""
        r = self.round(steps)
        return {**r, "wall": r["per_step_s"] * 1e6}


FIRST_INSTANTIATE = """
import json, os, sys, time
from fmpy.fmi2 import FMU2Slave
guid, unzipdir, identifier = sys.argv[1:4]
fmu = FMU2Slave(guid=guid, unzipDirectory=unzipdir, modelIdentifier=identifier, instanceName="plant")
t0 = time.perf_counter()
fmu.instantiate()
wall = time.perf_counter() - t0
fmu.freeInstance()
print(json.dumps(wall), flush=True)
os._exit(0)   # no interpreter teardown: pythonfmu's exit-time fault (orchestrator/leave.py)
"""


def first_instantiate(host: PlantHost) -> float:
    """fmi2Instantiate of the process's first instance, in a fresh Python (FMPy imported, the library
    loaded, neither timed): what a host pays once, where the python flavour starts its bundle."""
    r = subprocess.run([sys.executable, "-c", FIRST_INSTANTIATE, host.md.guid, str(host.unzipdir),
                        host.md.coSimulation.modelIdentifier], capture_output=True, text=True,
                       cwd=tempfile.gettempdir())
    if r.returncode:
        raise RuntimeError(f"first fmi2Instantiate in a fresh process failed ({r.returncode}): {r.stderr.strip()}")
    return float(r.stdout.split()[-1])


def native(args, tmp) -> dict:
    """The native FMUs (fmus/native_build.py) against the python flavour (pythonfmu), both built here
    into a folder of this run (the native build comes from its source-hash cache when it has one).
    (a, b) Plant.fmu in FMPy, rounds interleaved: per 2 ms step and fmi2Instantiate, medians.
    (c) paper_nominal's own 40 s through the native FMUs (`fmu` backend, our master) and on the direct
    backend, interleaved: the real-time factor of each and their ratio."""
    from fmus.build import build_one
    root = tmp / "native_section"
    dirs = {f: root / f"fmus_{f}" for f in FLAVOURS}
    for name in NATIVE_SCENARIO_MODELS:
        build_one(name, dirs["native"], flavour="native")
    build_one("Plant", dirs["python"], flavour="python")
    hosts = {f: PlantHost(dirs[f] / "Plant.fmu", root / f"unzipped_{f}") for f in FLAVOURS}
    steps = round(args.sim_time / PlantHost.STEP)
    rounds = max(5, args.repeats)
    # interleaved() keeps 4 decimals of what the cases return: microseconds and milliseconds here
    plant = interleaved({f: (lambda h=hosts[f]: h.timed(steps)) for f in FLAVOURS}, rounds)
    warm = interleaved({f: (lambda h=hosts[f]: h.round(1)["instantiate_s"] * 1e3) for f in FLAVOURS}, rounds)
    cold = interleaved({f: (lambda h=hosts[f]: first_instantiate(h) * 1e3) for f in FLAVOURS}, rounds)
    per_step = {f: plant[f]["median"] for f in FLAVOURS}   # us
    last = {f: np.array(plant[f]["last"]["outputs"]) for f in FLAVOURS}
    scale = np.maximum(np.abs(last["python"]), 1.0)
    worst = int(np.argmax(np.abs(last["native"] - last["python"]) / scale))
    diff = float(np.abs(last["native"] - last["python"])[worst] / scale[worst])

    repeats = max(1, args.repeats // 2)   # as `full`: the scenario's own 40 s per run
    cases = {b: (lambda b=b: run_once(SCENARIOS / "paper_nominal.toml", [], b, dirs["native"], tmp))
             for b in ("fmu", "direct")}
    res = interleaved(cases, repeats)
    rows = [{"backend": "fmu (native FMUs)" if b == "fmu" else b, "sim_time_s": r["last"]["final_time"],
             "wall_s": r["median"], "rtf": r["last"]["final_time"] / r["median"], "walls": r["walls"],
             "step_wall_last": r["last"]["step_wall"]} for b, r in res.items()]
    return {
        "plant": {"host": "fmpy.fmi2.FMU2Slave", "step_s": PlantHost.STEP, "steps_per_round": steps,
                  "rounds": rounds, "thrust_N": hosts["native"].thrust, "outputs": len(hosts["native"].outputs),
                  "per_step_us": per_step, "per_step_rounds_us": {f: plant[f]["walls"] for f in FLAVOURS},
                  "ratio": per_step["python"] / per_step["native"],
                  "last_outputs_max_rel_diff": diff,
                  "last_outputs_max_rel_diff_at": hosts["native"].output_names[worst] if diff else None},
        "instantiate": {"rounds": rounds,
                        "first_in_process_ms": {f: cold[f]["median"] for f in FLAVOURS},
                        "first_in_process_rounds_ms": {f: cold[f]["walls"] for f in FLAVOURS},
                        "again_ms": {f: warm[f]["median"] for f in FLAVOURS},
                        "again_rounds_ms": {f: warm[f]["walls"] for f in FLAVOURS}},
        "scenario": {"scenario": "paper_nominal", "repeats": repeats, "rows": rows,
                     "fmu_over_direct": res["fmu"]["median"] / res["direct"]["median"],
                     "target_rtf": TARGETS["rtf"]["fmu"]},
    }


# -- report -------------------------------------------------------------------------------------
def verdict(ok: bool) -> str:
    return "met" if ok else "not met"


def table(header: list[str], rows: list[list]) -> list[str]:
    """A Markdown table, then a blank line."""
    out = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    return out + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows] + [""]


def ratio_section(title: str, text: str, header: list[str], walls: list[float], ratio: float, target: float) -> list[str]:
    """A section of one ratio: its walls, the ratio, and the target (at most)."""
    cells = [f"{w:.2f}" for w in walls] + [f"{ratio:.3f}", f"<= {target:g}: {verdict(ratio <= target)}"]
    return [f"### {title}", "", text, ""] + table(header + ["ratio", "target"], [cells])


def markdown(args, res: dict) -> list[str]:
    lines = [SECTION, "",
             f"`python -m bench.run{' --quick' if args.quick else ''}` ({args.repeats} repeats, medians; "
             f"{args.sim_time} s of simulated time per run instead of the scenarios' 40 s, `--set stop_time=...`; "
             "wall time of the whole run: instantiation, initialisation, stepping and the CSV). "
             f"Machine: {res['machine']}.", ""]
    for name, error in res.get("failed", {}).items():
        lines += [f"**Section {name} failed in this run:** {error}", ""]
    if res.get("earlier"):
        lines += [f"Sections from an earlier run (`--only` ran the others): {', '.join(res['earlier'])}.", ""]
    if "runtime" in res:
        lines += runtime_markdown(res["runtime"])
    if "native" in res:
        lines += native_markdown(res["native"])
    if "kernels" in res:
        k = res["kernels"]
        lines += ["### Native kernels against numpy", "",
                  "The same runs, direct backend, with the default native (C) kernels and with every block "
                  "that has one set to `kernel = \"numpy\"`, the reference implementation.", ""] + table(
            ["scenario", "native (s)", "numpy (s)", "speed-up"],
            [[r["scenario"], f"{r['native_s']:.2f}", f"{r['numpy_s']:.2f}", f"{r['speedup']:.2f}"] for r in k["rows"]])
    if "master" in res:
        m = res["master"]
        lines += ratio_section(
            "Master overhead against libcosim",
            f"paper_nominal with `{' '.join('--set ' + s for s in m['set'])}` (Jacobi is libcosim's algorithm; at "
            "2 ms it diverges in both masters), exported by `quadload export`, libcosim driven as in "
            "orchestrator/export/libcosim_run.py with the same recorded variables; ours through the `fmu` "
            "backend on the same FMUs.", ["ours (s)", "libcosim (s)"], [m["ours_s"], m["libcosim_s"]],
            m["ratio"], TARGETS["master"])
    if "stiffness" in res:
        s = res["stiffness"]
        lines += ratio_section(
            "Stiffness", "plant_hover (the plant alone under constant thrust; paper_nominal's closed loop diverges "
            "at eps = 0.1, k = 100 N/m), direct backend, `--set plant.cable.eps=...`.",
            ["eps = 0.001 (s)", "eps = 0.1 (s)"], [s["wall_s"]["0.001"], s["wall_s"]["0.1"]], s["ratio"],
            TARGETS["stiffness"])
    if "size" in res:
        z, names = res["size"], {"fmu": "fmu (FMUs)", "direct": "direct"}
        lines += ["### Size", "",
                  f"{z['scenario']} as a user runs it for N quadrotors, `--set quadrotors=N --set "
                  f"stop_time={z['sim_time_s']:g}`, through the FMUs (the models for N built into the FMU folder "
                  "beforehand, untimed) and on the direct backend; wall time of the whole run over its base steps "
                  f"(2 ms), median of {z['repeats']} interleaved; the parts are the stepping times of the last "
                  "repeat.", ""]
        by = z["backends"]
        columns = (("wall_s", "wall (s)", ".2f"), ("per_step_ms", "per step (ms)", ".3f"))
        parts = ("plant", "ctrl", "att")
        lines += table(["N"] + [f"{names[b]}: {what}" for b in by for _, what, _ in columns]
                       + ["fmu: plant / load controller / attitude controllers (s)"],
                       [[n] + [f"{by[b][k][str(n)]:{f}}" for b in by for k, _, f in columns]
                        + [" / ".join(f"{by['fmu']['step_wall_last'][str(n)][k]:.2f}" for k in parts)]
                        for n in SIZES])
        lines += ["Fitted exponent of the wall time per step (~ N^a): " + "; ".join(
            f"{names[b]} a = {by[b]['exponent']:.2f}" for b in by) + f"; target a <= {z['target_exponent']:g}: "
            f"{verdict(all(by[b]['exponent'] <= z['target_exponent'] for b in by))}.", ""]
    if "sweep" in res:
        w = res["sweep"]
        lines += ["### Sweep throughput", ""]
        if not w.get("measured"):
            lines += [f"Not measured: {w['why']}.", ""]
        else:
            lines += [f"{w['cases']} cases of paper_nominal ({w['sim_time_s']} s each, direct backend, the "
                      "load controller's k_x varied) through `orchestrator.study.sweep_run.run_sweep`, a fresh output "
                      f"folder each time; median of {w['repeats']}"
                      + (f" (wall times, s: 1 process {w['walls']['1']}, 2 processes {w['walls']['2']})"
                         if "walls" in w else "") + ".", ""]
            lines += table(["processes", "cases per minute"], [[k, f"{w['per_minute'][k]:.1f}"] for k in ("1", "2")])
            lines += [f"Parallel efficiency: {w['efficiency']:.2f}; target >= {TARGETS['efficiency']}: "
                      f"{verdict(w['efficiency'] >= TARGETS['efficiency'])}.", ""]
    if "profile" in res:
        p = res["profile"]
        lines += ["### Profile", "",
                  f"cProfile of paper_nominal, {p['sim_time_s']} s, direct backend ({p['profiled_wall_s']} s "
                  "under the profiler).", ""]
        for key, title in (("by_cumulative", "cumulative (functions in components/: above them is only the "
                                              "master's call chain)"), ("by_own", "own")):
            lines += [f"Top ten by {title} time:", ""] + table(
                ["function", "calls", "own (s)", "cumulative (s)"],
                [[f"`{r['function']}`", r["calls"], f"{r['own_s']:.3f}", f"{r['cumulative_s']:.3f}"] for r in p[key]])
    return lines


def runtime_markdown(r: dict) -> list[str]:
    lines = ["### Whole runs against the floor", "",
             "Each scenario's own 40 s, each run a whole process (`python -m bench.whole_run SCENARIO BACKEND`: "
             "Python's start, the imports, instantiation, initialisation, stepping, the CSV and the summary; "
             "the FMUs already built), median of "
             f"{r['repeats']}, backends interleaved. The floor is the time the models spent inside their own "
             "fmi2DoStep in the same runs (timed around each call by the master's C loop, "
             "orchestrator/stepper.c): the C models alone, the same steps, no master; `floor / wall` is the "
             "share of the whole process it is. libcosim runs the exported system in its C++ master, which is "
             "Jacobi only: paper_nominal's gains need Gauss-Seidel (under Jacobi it diverges at t = 0.25 s in "
             "every master), so libcosim is measured on multirate_default under Jacobi.", ""]
    lines += table(["scenario", "backend", "wall (s)", "real-time factor", "target", "floor (s)", "floor / wall"],
                   [[r_["scenario"] + "".join(f" `{x}`" for x in r_["set"]), r_["backend"], f"{r_['wall_s']:.2f}",
                     f"{r_['rtf']:.1f}", f">= {r_['target_rtf']:g}: {verdict(r_['rtf'] >= r_['target_rtf'])}",
                     f"{r_['floor_s']:.3f}", f"{r_['of_floor']:.3f}"] for r_ in r["rows"]])
    lines += ["FMI overhead, fmu over direct (the same C models, as FMU files through FMPy against the build "
              "cache's binaries in process): " + "; ".join(
                  f"{f['scenario']}{''.join(' ' + x for x in f['set'])} {f['ratio']:.3f}" for f in r["fmi"])
              + f"; target <= {r['target_fmi']}: {verdict(all(f['ratio'] <= r['target_fmi'] for f in r['fmi']))}.", ""]
    return lines


def native_markdown(n: dict) -> list[str]:
    p, i, sc = n["plant"], n["instantiate"], n["scenario"]
    lines = ["### Native FMUs against the python flavour", "",
             "Both flavours built by this run (`python -m fmus.build`, native and `--flavour python`, the python "
             "flavour holding the numpy blocks) into a folder of its own. Plant.fmu in FMPy "
             f"(`fmpy.fmi2.FMU2Slave`): per {p['step_s'] * 1e3:g} ms step, set the four thrusts "
             f"(quad[j].f = {p['thrust_N']:.3f} N, hover), fmi2DoStep, get all {p['outputs']} outputs, on arrays "
             f"built once as the fmu backend does; {p['steps_per_round']} steps per round, a fresh instance each "
             f"round, median of {p['rounds']} interleaved rounds. fmi2Instantiate: the first one in a fresh "
             "Python (FMPy imported and the library loaded beforehand, not timed) and again in the same "
             f"process, medians of {i['rounds']} interleaved.", ""]
    lines += table(["Plant.fmu in FMPy", "native", "python flavour", "python / native"],
                   [["us per 2 ms step", f"{p['per_step_us']['native']:.1f}", f"{p['per_step_us']['python']:.1f}",
                     f"{p['ratio']:.1f}"],
                    ["fmi2Instantiate, first in a process (ms)", f"{i['first_in_process_ms']['native']:.3f}",
                     f"{i['first_in_process_ms']['python']:.1f}",
                     f"{i['first_in_process_ms']['python'] / i['first_in_process_ms']['native']:.0f}"],
                    ["fmi2Instantiate, again (ms)", f"{i['again_ms']['native']:.3f}", f"{i['again_ms']['python']:.1f}",
                     f"{i['again_ms']['python'] / i['again_ms']['native']:.0f}"]])
    diff = p["last_outputs_max_rel_diff"]
    lines += ["After the last round the two flavours' outputs are " + (
        "identical, every bit." if diff == 0 else
        f"within {diff:.1e} of each value's magnitude (at least 1; largest at {p['last_outputs_max_rel_diff_at']})."), ""]
    lines += [f"paper_nominal unchanged (its 40 s), our master, median of {sc['repeats']}, interleaved: the fmu "
              "backend on the native FMUs built above, and the direct backend.", ""]
    lines += table(["backend", "simulated (s)", "wall (s)", "real-time factor", "target"],
                   [[r["backend"], f"{r['sim_time_s']:g}", f"{r['wall_s']:.2f}", f"{r['rtf']:.2f}",
                     f">= {sc['target_rtf']:g}: {verdict(r['rtf'] >= sc['target_rtf'])}"] for r in sc["rows"]])
    lines += [f"fmu (native) / direct: {sc['fmu_over_direct']:.3f}. Stepping time per instance in the last run (s): "
              + "; ".join(f"{r['backend']}: " + ", ".join(f"{k} {v:.2f}" for k, v in r["step_wall_last"].items())
                          for r in sc["rows"]) + ".", ""]
    return lines


def write_doc(lines: list[str]) -> None:
    text = DOC.read_text() if DOC.exists() else "# Benchmarks\n\n"
    start = text.find(SECTION)
    if start >= 0:
        end = text.find("\n## ", start + 1)
        text = text[:start] + text[end + 1:] if end >= 0 else text[:start]
    DOC.write_text(text.rstrip() + "\n\n" + "\n".join(lines).rstrip() + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 repeats of 1 s runs")
    ap.add_argument("--repeats", type=int, help="runs per figure (default 5, --quick 3)")
    ap.add_argument("--sim-time", type=float, help="simulated seconds per run (default 4, --quick 1)")
    ap.add_argument("--only", nargs="+", choices=SECTIONS, help="sections to run (default: all)")
    ap.add_argument("--fmus", type=Path, default=ROOT / "build" / "fmus", help="folder of the built FMUs")
    ap.add_argument("--no-doc", action="store_true", help="write the JSON files only")
    args = ap.parse_args(argv)
    args.repeats = args.repeats or (3 if args.quick else 5)
    args.sim_time = args.sim_time or (1.0 if args.quick else 4.0)
    only = set(args.only or SECTIONS)
    res = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
                      f"numpy {np.__version__}"}
    RESULTS.mkdir(parents=True, exist_ok=True)
    # each measurement: the sections it gives, and a function returning them as section -> result
    measurements = [((name,), lambda args, tmp, fn=globals()[name], name=name: {name: fn(args, tmp)})
                    for name in SECTIONS]
    with tempfile.TemporaryDirectory(prefix="quadload_bench_") as tmp:
        tmp = Path(tmp)
        for names, measure in measurements:
            if not only & set(names):
                continue
            label = "+".join(names)
            try:   # one failed section is reported and the others still run; each is saved when done
                done = measure(args, tmp)
            except Exception as exc:  # noqa: BLE001 - the message goes to the report and the exit status
                for name in names:
                    res.setdefault("failed", {})[name] = f"{type(exc).__name__}: {exc}"
                print(f"bench: {label} FAILED: {exc}", flush=True)
                continue
            for key, value in done.items():
                res[key] = value
                (RESULTS / f"{key}.json").write_text(json.dumps({"machine": res["machine"], **value}, indent=2,
                                                                default=str) + "\n")
            print(f"bench: {label} done", flush=True)
    for name in SECTIONS:   # the doc shows every section: those not run now from their last results
        if name not in res and name not in res.get("failed", {}) and (RESULTS / f"{name}.json").exists():
            res[name] = json.loads((RESULTS / f"{name}.json").read_text())
            res.setdefault("earlier", []).append(name)
    lines = markdown(args, res)
    if not args.no_doc:
        write_doc(lines)
    print("\n".join(lines))
    return 1 if res.get("failed") else 0


if __name__ == "__main__":
    from orchestrator.leave import entry   # os._exit after FMU binaries were loaded (pythonfmu's exit fault)
    entry(main)
