"""One run: scenario -> models -> checked structure -> instances -> master, with results on disk.

Whatever happens once instances exist, every instance is closed (terminated where FMI allows,
always freed), the CSV keeps what was recorded and summary.json says ok, failed or interrupted and
why. Warnings (of the structure, then of the instances as they run) go to `on_warning` once each and
into summary.json.

The run holds its folder's lock (lock.py) from before it touches a file to after its last one: it
first removes the files of the run before (run_folder.py), then writes its own. Given a StopRequest
(signals.py), it stops at the first base step boundary after the request, with status interrupted.
"""
from __future__ import annotations

import contextlib
import datetime
import re
import time as clock
from dataclasses import dataclass
from pathlib import Path

from . import patterns
from .algorithm import Master
from .backends import make_backend
from .errors import SimulationError
from .lock import folder_lock
from .manipulators import Overrides
from .observers import FiniteGuard
from .results import CSV_NAME, SUMMARY_NAME, CsvRecorder, RecordingError, environment, write_summary
from .run_folder import remove_previous
from .scoring import ErrorScores
from .signals import Interrupted, name
from .scenario import load_scenario
from .structure import build_structure
from .timebase import to_seconds


@dataclass
class RunResult:
    status: str  # "ok", "failed" or "interrupted"
    error: str | None
    folder: Path
    summary: dict
    signal: int | None = None  # the signal that interrupted it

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


def _where_set(structure, error: SimulationError) -> str:
    """For an error about a parameter ("parameter 'attach[j].r': ..."), where the scenario set it."""
    m = re.search(r"parameter '([^']+)'", error.detail)
    if not m or error.instance not in structure.order:
        return ""
    named = re.compile(re.escape(m[1]).replace(r"\[j\]", r"\[\d+\]") + r"(\[[\d,]+\])?\Z")
    model = structure.instance(error.instance).model
    denoted = [v for v in model.names("parameter", "input") if named.match(v)]
    if not denoted:
        return ""
    hits = [s for s in structure.scenario.instance(error.instance).settings
            if any(v == s.name or patterns.match(s.name, v) is not None for v in denoted)]
    if not hits:
        return " [not set by the scenario: the model's default]"
    return " [set by " + "; ".join(dict.fromkeys(f"{s.where}: {s.key}" for s in hits)) + "]"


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
                 fmu_dir: Path | None = None, observers=(), on_warning=None, on_notice=None, stop=None,
                 then=None) -> RunResult:
    """Run a scenario file; ScenarioError before anything runs, FolderLocked if another process
    writes the folder, else a RunResult. on_notice(text) hears of a stale lock taken over and of the
    files of the run before replaced; stop() true ends the run at a step boundary; then(folder, claim)
    runs after a completed run, still holding the folder, claim(name) listing a file it writes."""
    began = clock.monotonic()
    with opened(path, assignments, backend, fmu_dir) as (structure, host):
        sc = structure.scenario
        folder = Path(out) if out is not None else Path("results") / sc.path.stem
        with folder_lock(folder, "run", on_notice):
            replaced = remove_previous(folder, on_notice)
            if replaced and on_notice is not None:
                on_notice(f"{folder}: replaced the files of the run before: {', '.join(replaced)}")
            summary = {"scenario": str(sc.path), "description": sc.description, "set": list(assignments),
                       "backend": backend, "coupling": sc.coupling, "extrapolation": sc.extrapolation,
                       "started": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                       "status": "running", "error": None, "wall_time": None, "versions": environment(),
                       "warnings": list(structure.warnings), "order": list(structure.order),
                       "connections": [f"{c.source}.{c.output} -> {c.target}.{c.input}" for c in structure.connections],
                       "times": {"start": to_seconds(sc.start), "stop": to_seconds(sc.stop),
                                 "base_step": to_seconds(sc.base_step),
                                 "record_interval": to_seconds(sc.record_interval)},
                       "start_values": {i.name: dict(i.values) for i in structure.instances},
                       "files": [SUMMARY_NAME, CSV_NAME]}
            write_summary(folder, summary)
            for w in structure.warnings:
                if on_warning is not None:
                    on_warning(w)
            scores = [ErrorScores(sc.metrics, sc.where())] if sc.metrics else []
            result = _execute(structure, host, folder, summary, [CsvRecorder(folder / CSV_NAME), FiniteGuard(),
                              *scores, *observers], began, on_warning, stop)
            if then is not None and result.status == "ok" and not (stop is not None and stop()):
                then(folder, lambda name: _claim(folder, summary, name))
            return result


def _claim(folder: Path, summary: dict, name: str) -> None:
    if name not in summary["files"]:
        summary["files"].append(name)
        write_summary(folder, summary)


def _interruption(master: Master | None, signum: int | None) -> str:
    by = f"by {name(signum)}" if signum is not None else "(KeyboardInterrupt)"
    return f"interrupted {by}" + (f" at t = {master.seconds(master.m)!r} s" if master is not None else "")


def _execute(structure, host, folder: Path, summary: dict, observers: list, began: float, on_warning=None,
             stop=None) -> RunResult:
    slaves, master, status, error, signum = {}, None, "failed", None, None
    try:
        for inst in structure.instances:
            slaves[inst.name] = host.instantiate(inst.model, inst.name, inst.values)
        master = Master(structure, slaves, observers, [Overrides(structure.overrides)], on_warning)
        master.initialize()
        master.run(stop)
        if stop is not None and stop():
            status, signum = "interrupted", stop.signum
            error = _interruption(master, signum)
        else:
            master.terminate()
            observers[0].flush()  # a full disk fails the run before it is called complete
            status = "ok"
    except SimulationError as e:
        error = str(e) + _where_set(structure, e)
    except RecordingError as e:
        error = str(e)
    except KeyboardInterrupt as e:
        status, signum = "interrupted", e.signum if isinstance(e, Interrupted) else None
        error = _interruption(master, signum)
        raise
    except Exception as e:  # a bug: keep the record of it, and let it surface
        error = f"internal error: {type(e).__name__}: {e}"
        raise
    finally:
        if master is not None:
            master.collect_warnings()  # also what was logged during a failed call
            more = [f"... and {master.more_warnings} more warnings"] if master.more_warnings else []
            summary["warnings"] = list(structure.warnings) + master.warnings + more
            if more and on_warning is not None:
                on_warning(more[0])
        for slave in reversed(list(slaves.values())):
            slave.close()
        for obs in observers:
            try:
                obs.finish(status)
            except RecordingError as e:  # the rows of a run that stopped could not all be written either
                error = f"{error}; {e}" if error else str(e)
        summary.update(status=status, error=error, wall_time=round(clock.monotonic() - began, 3), models=host.provenance(),
                       metrics=_metrics(master, structure, observers[0]),
                       scores=next((o.result() for o in observers if isinstance(o, ErrorScores)), {}))
        try:
            write_summary(folder, summary)
        except OSError as e:
            lost = f"{folder / SUMMARY_NAME} could not be written: {e}"
            status, error = "failed", f"{error}; and {lost}" if error else lost
    return RunResult(status, error, folder, summary, signum)
