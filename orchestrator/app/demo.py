"""A short plant demo: Plant.fmu alone in FMPy, hovering, then a thrust pulse on one quadrotor.

    python -m orchestrator.app.demo --fmus build/fmus --out results/demo

It shows that the exported plant runs in an independent importer, and writes its trajectory as CSV.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def hover_thrust(md) -> float:
    """(m_Q + m_L / n) g from the FMU's own start values: what holds the load still."""
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"}
    n = sum(1 for v in md.modelVariables if v.name.endswith("].f") and v.causality == "input")
    return (start["m_Q"] + start["m_L"] / n) * start["g"], n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmus", default="build/fmus", help="folder with Plant.fmu (python -m fmus.build)")
    ap.add_argument("--out", default="results/demo", help="folder for plant_demo.csv")
    ap.add_argument("--stop-time", type=float, default=3.0)
    args = ap.parse_args(argv)
    from fmpy import read_model_description, simulate_fmu
    from fmpy.util import write_csv

    fmu = Path(args.fmus) / "Plant.fmu"
    if not fmu.exists():
        print(f"error: {fmu} not found; build it with: python -m fmus.build --out {args.fmus}", file=sys.stderr)
        return 2
    md = read_model_description(fmu)
    f0, n = hover_thrust(md)
    t = np.array([0.0, 1.0, 1.0, 1.2, 1.2, args.stop_time])
    pulse = np.array([1.0, 1.0, 1.3, 1.3, 1.0, 1.0])        # +30 % thrust on quadrotor 1 for 0.2 s
    names = [f"quad[{j}].f" for j in range(1, n + 1)]
    signals = np.zeros(len(t), dtype=[("time", float)] + [(nm, float) for nm in names])
    signals["time"] = t
    for j, nm in enumerate(names):
        signals[nm] = f0 * (pulse if j == 0 else 1.0)
    start = {"init.load.x[3]": 2.0}
    start.update({f"init.cable[{j}].l": 1.0 + (2.0 * 9.81 / n) / 1e4 for j in range(1, n + 1)})  # static stretch
    record = ["load.x[1]", "load.x[2]", "load.x[3]", "cable[1].tension", "cable[2].tension", "cable[1].l",
              "energy.kinetic", "energy.potential"]
    res = simulate_fmu(str(fmu), stop_time=args.stop_time, step_size=1e-3, output_interval=1e-2,
                       input=signals, start_values=start, output=record)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(str(out / "plant_demo.csv"), res)
    last = res[-1]
    print(f"Plant.fmu, {n} quadrotors, hover thrust {f0:.4f} N each, pulse on quadrotor 1 at t = 1.0-1.2 s")
    print(f"t = {last['time']:.2f} s: load x = [{last['load.x[1]']:+.4f}, {last['load.x[2]']:+.4f}, "
          f"{last['load.x[3]']:+.4f}] m, tensions {last['cable[1].tension']:.3f} / {last['cable[2].tension']:.3f} N")
    print(f"wrote {out / 'plant_demo.csv'} ({len(res)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
