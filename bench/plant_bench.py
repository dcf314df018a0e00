"""Plant-alone benchmark: wall time per 1 ms of simulated time, and accuracy against a fine-step run.

    .venv/bin/python -m bench.plant_bench [--repeats 3] [--sim-time 2]

Writes bench/results/plant.json and the "Plant alone" section of docs/benchmarks.md. The Cartesian
formulation runs as the Plant's C model (its native FMU from the build cache, in this process
through FMPy, the calls a master makes) and as its numpy block, the reference; the coordinates
formulation and the reduced plant as their numpy blocks. Every figure is a median over repeats
measured in this one run, so ratios compare like with like.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from components.interface import vec
from components.plant.block import ElasticPlant, ReducedPlant
from components.plant.params import PlantParams, cable_from_eps

H = 1e-3
ROOT = Path(__file__).resolve().parents[1]


def inputs(p: PlantParams, t: float):
    j = np.arange(1, p.n + 1)
    f = (p.m_Q + p.m_L / p.n) * p.g * (1 + 0.1 * np.sin(2 * t + j))
    M1 = 2e-3 * np.sin(1.5 * t + j)
    M2 = 2e-3 * np.cos(1.3 * t + 2 * j)
    return f, M1, M2


class NativePlant:
    """The Plant's native FMU with a block's set/initialize/step/get, on value-reference arrays."""

    def __init__(self):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        from fmus.native_build import cached_build
        path = cached_build("Plant")
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier="Plant",
                             instanceName="bench")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.inputs, self.initialized = {}, False

    def set(self, name, value):
        if self.initialized:   # the inputs of a step go in one fmi2SetReal, as a master sets them
            self.inputs[self.vr[name]] = float(value)
        elif self.types[name] == "Real":
            self.fmu.setReal([self.vr[name]], [float(value)])
        else:
            self.fmu.setInteger([self.vr[name]], [int(value)])

    def initialize(self, t0):
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.initialized = True

    def step(self, t, h):
        self.fmu.setReal(list(self.inputs), list(self.inputs.values()))
        self.fmu.doStep(t, h)

    def get(self, name):
        return self.fmu.getReal([self.vr[name]])[0]


def run(block, sim_time, params):
    """Steps the block like a master would (set inputs, step, read outputs); returns (wall, X)."""
    p = PlantParams.paper()
    block.set("init.load.x[3]", 2.0)
    for k, v in params.items():
        block.set(k, v)
    block.initialize(0.0)
    names = vec("load.x")
    X = []
    t0 = time.perf_counter()
    for i in range(int(round(sim_time / H))):
        f, M1, M2 = inputs(p, i * H)
        for j in range(p.n):
            block.set(f"quad[{j + 1}].f", float(f[j]))
            block.set(f"quad[{j + 1}].M[1]", float(M1[j]))
            block.set(f"quad[{j + 1}].M[2]", float(M2[j]))
        block.step(i * H, H)
        X.append([block.get(n) for n in names])
    return time.perf_counter() - t0, np.array(X)


def case(label, make, params, sim_time, repeats, block=None):
    """block: the numpy block whose integrator tells the sub-steps and order (default: make's)."""
    walls = []
    for _ in range(repeats):
        w, X = run(make(), sim_time, params)
        walls.append(w)
    _, Xf = run(make(), sim_time, {**params, "integrator.max_step": H / 16})
    blk = (block or make)()
    for k, v in params.items():
        blk.set(k, v)
    blk.initialize(0.0)
    it = blk.integrator
    return {
        "case": label, "us_per_ms": 1e6 * statistics.median(walls) / (sim_time / H),
        "error_vs_fine_m": float(np.max(np.abs(X - Xf))),
        "substeps_per_ms": it.substeps(H), "order": getattr(it, "order", 4),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sim-time", type=float, default=2.0)
    args = ap.parse_args(argv)
    rows = []
    for eps in (0.1, 0.01, 0.001):
        k, c = cable_from_eps(eps)
        prm = {"cable.k": k, "cable.c": c}
        rows.append(case(f"elastic, cartesian, eps={eps}", NativePlant, prm, args.sim_time, args.repeats, ElasticPlant))
        rows.append(case(f"elastic, cartesian (numpy kernel), eps={eps}", ElasticPlant, prm, args.sim_time,
                         args.repeats))
        rows.append(case(f"elastic, coordinates (RK4), eps={eps}", lambda: ElasticPlant(formulation="coordinates"),
                         {**prm, "integrator.max_step": min(H, 0.25 / (c * PlantParams.paper().inverse_mass_bound()))},
                         args.sim_time, args.repeats))
    rows.append(case("reduced (RK4)", ReducedPlant, {}, args.sim_time, args.repeats))
    cart = {r["case"]: r for r in rows if "cartesian" in r["case"]}
    ratio = cart["elastic, cartesian, eps=0.001"]["us_per_ms"] / cart["elastic, cartesian, eps=0.1"]["us_per_ms"]
    speedup = {eps: cart[f"elastic, cartesian (numpy kernel), eps={eps}"]["us_per_ms"]
               / cart[f"elastic, cartesian, eps={eps}"]["us_per_ms"] for eps in (0.1, 0.01, 0.001)}
    result = {"machine": platform.processor() or platform.machine(), "python": platform.python_version(),
              "sim_time_s": args.sim_time, "repeats": args.repeats, "rows": rows,
              "stiffness_cost_ratio_eps0.001_over_eps0.1": ratio,
              "native_speedup_over_numpy": {str(e): x for e, x in speedup.items()}}
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "plant.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = report(result)
    write_section(lines)
    for line in lines[5:]:
        print(line)


def report(result: dict) -> list[str]:
    """The "Plant alone" section of docs/benchmarks.md from a bench/results/plant.json."""
    lines = ["## Plant alone", "",
             f"`python -m bench.plant_bench --repeats {result['repeats']} --sim-time {result['sim_time_s']}`: the plant "
             "block stepped at 1 ms with smooth inputs, median wall time of the repeats; the error is the largest load "
             "position difference against the same run with 16x finer internal steps. Target: at most 100 us per "
             "1 ms, and eps = 0.001 no more than 2x the cost of eps = 0.1. 'cartesian' is the Plant's C model "
             "(components/native/models/plant.c, its native FMU through FMPy: the FMI calls are in the figure); "
             "'(numpy kernel)' its numpy block, the reference.", "",
             "| case | us per 1 ms | sub-steps per 1 ms | order | error vs fine (m) |", "| --- | --- | --- | --- | --- |"]
    for r in result["rows"]:
        lines.append(f"| {r['case']} | {r['us_per_ms']:.0f} | {r['substeps_per_ms']} | {r['order']} | {r['error_vs_fine_m']:.1e} |")
    speedup = result["native_speedup_over_numpy"]
    lines += ["", f"Stiffness cost ratio (cartesian, eps = 0.001 over eps = 0.1): "
              f"{result['stiffness_cost_ratio_eps0.001_over_eps0.1']:.2f}. C model over numpy block, per 1 ms: "
              + ", ".join(f"{x:.1f}x at eps = {e}" for e, x in speedup.items()) + ".", ""]
    return lines


def write_section(lines: list[str]) -> None:
    """Replace the "Plant alone" section of docs/benchmarks.md where it stands (or append it)."""
    doc = ROOT / "docs" / "benchmarks.md"
    text = doc.read_text() if doc.exists() else "# Benchmarks\n"
    start = text.find("## Plant alone")
    if start >= 0:
        end = text.find("\n## ", start + 1)
        text = text[:start] + "\n".join(lines) + ("\n" + text[end + 1:] if end >= 0 else "")
    else:
        text = text.rstrip() + "\n\n" + "\n".join(lines)
    doc.write_text(text)


if __name__ == "__main__":
    main()
