"""One run: scenario -> models -> checked structure -> instances -> master, with results on disk.

Whatever happens once instances exist, every instance is closed (terminated where FMI allows,
always freed), the CSV keeps what was recorded and summary.json says ok or failed and why.
"""
from __future__ import annotations

import contextlib
import datetime
import time as clock
from dataclasses import dataclass
from pathlib import Path

from .algorithm import Master
from .backends import make_backend
from .errors import SimulationError
from .manipulators import Overrides
from .observers import FiniteGuard
from .results import CSV_NAME, CsvRecorder, environment, write_summary
from .scenario import load_scenario
from .structure import build_structure
from .timebase import to_seconds


@dataclass
class RunResult:
    status: str  # "ok" or "failed"
    error: str | None
    folder: Path
    summary: dict

    @property
    def csv(self) -> Path:
        return self.folder / CSV_NAME


def _metrics(master: Master | None, structure, recorder: CsvRecorder) -> dict:
    if master is None:
        return {"final_time": None, "samples": recorder.rows, "instances": {}}
    return {"final_time": master.seconds(master.m), "base_steps": master.m, "samples": recorder.rows,
            "instances": {r.name: {"model": structure.instance(r.name).model.name, "step": to_seconds(r.n * master.base),
                                   "steps": r.steps, "step_wall_time": round(r.wall, 6)}
                          for r in master.runs.values()}}


@contextlib.contextmanager
def opened(path, assignments=(), backend: str = "fmu", fmu_dir: Path | None = None):
    """(structure, backend) of a scenario file, checked; the backend is closed on leaving."""
    sc = load_scenario(path, assignments, fmu_dir)
    host = make_backend(backend, sc)
    try:
        models = {i.model: host.model(i.model, f"instances.{i.name}.model") for i in sc.instances}
        yield build_structure(sc, models), host
    finally:
        host.close()


def check_scenario(path, assignments=(), backend: str = "fmu", fmu_dir: Path | None = None):
    """The checked SystemStructure of a scenario, without running it (ScenarioError if it cannot run)."""
    with opened(path, assignments, backend, fmu_dir) as (structure, _):
        return structure


def run_scenario(path, out: Path | None = None, assignments=(), backend: str = "fmu",
                 fmu_dir: Path | None = None, observers=()) -> RunResult:
    """Run a scenario file; ScenarioError before anything runs, else a RunResult (ok or failed)."""
    began = clock.monotonic()
    with opened(path, assignments, backend, fmu_dir) as (structure, host):
        sc = structure.scenario
        folder = Path(out) if out is not None else Path("results") / sc.path.stem
        folder.mkdir(parents=True, exist_ok=True)
        summary = {"scenario": str(sc.path), "description": sc.description, "set": list(assignments),
                   "backend": backend, "coupling": sc.coupling, "extrapolation": sc.extrapolation,
                   "started": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                   "status": "running", "error": None, "wall_time": None, "versions": environment(),
                   "warnings": list(structure.warnings), "order": list(structure.order),
                   "connections": [f"{c.source}.{c.output} -> {c.target}.{c.input}" for c in structure.connections],
                   "files": {"csv": CSV_NAME}}
        write_summary(folder, summary)
        return _execute(structure, host, folder, summary, [CsvRecorder(folder / CSV_NAME), FiniteGuard(), *observers],
                        began)


def _execute(structure, host, folder: Path, summary: dict, observers: list, began: float) -> RunResult:
    slaves, master, status, error = {}, None, "failed", None
    try:
        for inst in structure.instances:
            slaves[inst.name] = host.instantiate(inst.model, inst.name)
        master = Master(structure, slaves, observers, [Overrides(structure.overrides)])
        master.initialize()
        master.run()
        status = "ok"
    except SimulationError as e:
        error = str(e)
    except KeyboardInterrupt:
        error = "interrupted"
        raise
    except Exception as e:  # a bug: keep the record of it, and let it surface
        error = f"internal error: {type(e).__name__}: {e}"
        raise
    finally:
        for slave in reversed(list(slaves.values())):
            slave.close()
        for obs in observers:
            obs.finish(status)
        summary.update(status=status, error=error, wall_time=round(clock.monotonic() - began, 3),
                       metrics=_metrics(master, structure, observers[0]))
        write_summary(folder, summary)
    return RunResult(status, error, folder, summary)
