"""Run a sweep's cases in parallel, each a co-simulation of its own, keeping every finished one.

Executors follow concurrent.futures: local processes by default (spawned, so no FMU library or
interpreter state is inherited), or a Dask distributed cluster given its scheduler address
(`Client(address).get_executor()`): an existing engine for users who outgrow one machine. A case
runs in a temporary folder on the worker and its files come back as bytes, which this process
writes into cases/<key>/ through a rename: a case folder exists only once complete, so a sweep
interrupted at any point (a worker killed included) resumes by re-running exactly the cases without
a folder. The case's record (case.json) holds the size and SHA-256 of each file its run recorded
(summary.json aside: it is checked by its status), and a case counts as finished only while its files
still have them: one cut, changed or lost since runs again, with a notice. The sweep holds its
folder's lock (orchestrator/lock.py) while it runs.
"""
from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import json
import multiprocessing
import os
import shutil
import tempfile
import threading
import time as clock
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

from components.errors import QuadloadError

from ..errors import ScenarioError
from ..lock import folder_lock
from ..results import SUMMARY_NAME, load_summary
from .sweep import Case, Sweep

CASE_FILE = "case.json"
_one_at_a_time = threading.Lock()  # Dask may run tasks in threads; FMPy's logger and pythonfmu are process-wide


class WorkerLost(QuadloadError, RuntimeError):
    """A worker process ended in the middle of a case (killed, out of memory): names the sweep and the case."""


@dataclass(frozen=True)
class CaseResult:
    case: Case
    folder: Path
    status: str  # "ok" or "failed" (the run stopped: diverged, discarded, ...)
    error: str | None
    reused: bool  # finished by an earlier run of the sweep


def run_case(base: str, assignments: tuple[str, ...], backend: str, fmu_dir: str | None) -> dict:
    """Worker side: one co-simulation in a temporary folder -> its files (bytes), status and error."""
    from ..run import run_scenario
    with _one_at_a_time, tempfile.TemporaryDirectory(prefix="quadload-case-") as tmp:
        result = run_scenario(Path(base), Path(tmp), assignments, backend, Path(fmu_dir) if fmu_dir else None)
        files = {p.name: p.read_bytes() for p in sorted(Path(tmp).iterdir()) if p.is_file()}
    return {"status": result.status, "error": result.error, "files": files}


def _store(folder: Path, case: Case, outcome: dict) -> CaseResult:
    tmp = folder.with_name(folder.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for name, data in outcome["files"].items():
        (tmp / name).write_bytes(data)
    record = {"name": case.name, "labels": [[a, v] for a, v in case.labels], "set": list(case.assignments),
              "status": outcome["status"], "error": outcome["error"], "outputs": _outputs(outcome["files"])}
    (tmp / CASE_FILE).write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    shutil.rmtree(folder, ignore_errors=True)
    os.replace(tmp, folder)
    return CaseResult(case, folder, outcome["status"], outcome["error"], False)


def _outputs(files: dict[str, bytes]) -> dict:
    """name -> {bytes, sha256} of the files a case's run recorded, summary.json aside."""
    return {name: {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
            for name, data in sorted(files.items()) if name != SUMMARY_NAME}


def _file_digest(path: Path) -> dict | None:
    try:
        with open(path, "rb") as f:
            digest = hashlib.file_digest(f, "sha256")
            return {"bytes": f.tell(), "sha256": digest.hexdigest()}
    except OSError:
        return None


def _not_whole(folder: Path, outputs) -> str | None:
    """What is wrong with the recorded outputs of a case folder, or None if each file is as its run wrote it."""
    if not isinstance(outputs, dict) or not outputs:
        return f"{folder / CASE_FILE} records no sizes and hashes of its files"
    for name, want in sorted(outputs.items()):
        if not isinstance(want, dict) or Path(name).name != name:
            return f"{folder / CASE_FILE} records '{name}' in no known form"
        found = _file_digest(folder / name)
        if found is None:
            return f"{folder / name} cannot be read"
        if found["bytes"] != want.get("bytes"):
            return f"{folder / name} has {found['bytes']} bytes, its run wrote {want.get('bytes')}"
        if found["sha256"] != want.get("sha256"):
            return f"{folder / name} is not the file its run wrote (its SHA-256 differs)"
    return None


def _finished(folder: Path, case: Case, on_notice=None) -> CaseResult | None:
    try:
        record = json.loads((folder / CASE_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("set") != list(case.assignments) \
            or record.get("status") not in ("ok", "failed"):
        return None
    summary = load_summary(folder)
    if summary is None or summary.get("status") != record["status"]:
        said = "has no readable summary.json" if summary is None else f"says '{summary.get('status')}'"
        _say(on_notice, f"case '{case.name}': {folder / SUMMARY_NAME} {said}, not the finished run: it runs again")
        return None
    wrong = _not_whole(folder, record.get("outputs"))
    if wrong is not None:
        _say(on_notice, f"case '{case.name}': {wrong}: it runs again")
        return None
    return CaseResult(case, folder, record["status"], record.get("error"), True)


def _say(on_notice, text: str) -> None:
    if on_notice is not None:
        on_notice(text)


@contextlib.contextmanager
def executor(workers: int | None = None, scheduler: str | None = None):
    """A concurrent.futures executor: `workers` spawned processes, or the Dask cluster at `scheduler`."""
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise ScenarioError("--scheduler", scheduler, "needs the package 'distributed' "
                                "(pip install 'quadload[dask]')") from None
        try:
            client = Client(scheduler, timeout=30)
        except OSError as e:
            raise ScenarioError("--scheduler", scheduler, f"cannot reach the Dask scheduler: {e}") from None
        try:
            yield client.get_executor(pure=False)
        finally:
            client.close()
        return
    if workers is not None and workers < 1:
        raise ScenarioError("--workers", str(workers), "must be a whole number >= 1")
    pool = cf.ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1,
                                  mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
    except BaseException:  # interrupted, or a case's bug: do not start what is still queued
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


@contextlib.contextmanager
def shared_executor(workers: int | None = None, scheduler: str | None = None):
    """pool() -> executor(workers, scheduler), made at the first call and kept until the context ends:
    the sweeps of a study run in one (its worker processes start once), and a study whose cases are
    all reused starts none, nor reaches for a Dask scheduler."""
    with contextlib.ExitStack() as stack:
        made = []

        def pool():
            if not made:
                made.append(stack.enter_context(executor(workers, scheduler)))
            return made[0]
        yield pool


def check_cases(sweep: Sweep, fmu_dir: Path | None = None) -> None:
    """Every case's scenario loads and connects (ScenarioError naming the case), before any runs."""
    from ..run import check_scenario
    for case in sweep.cases:
        try:
            check_scenario(sweep.base, case.assignments, sweep.backend, fmu_dir)
        except ScenarioError as e:
            raise ScenarioError(str(sweep.path), f"case '{case.name}'", str(e)) from None


def run_sweep(sweep: Sweep, out: Path, workers: int | None = None, scheduler: str | None = None,
              fmu_dir: Path | None = None, on_progress=None, check: bool = True, on_notice=None,
              pool=None) -> list[CaseResult]:
    """Run the cases of `sweep` not yet finished in out/cases/; results in the sweep's case order.

    on_progress(done, total, failed, wall_seconds) is called after each case (reused ones first);
    check=False skips checking the cases' scenarios (the caller did); on_notice(text) hears of a
    stale lock taken over and of case folders whose run did not finish. pool: a shared_executor()'s
    pool, to run the cases in; without it an executor is made from `workers` and `scheduler` for this
    sweep."""
    if check:
        check_cases(sweep, fmu_dir)
    with folder_lock(out, "sweep", on_notice):
        return _run_cases(sweep, Path(out), workers, scheduler, fmu_dir, on_progress, on_notice, pool)


def _run_cases(sweep: Sweep, out: Path, workers, scheduler, fmu_dir, on_progress, on_notice,
               pool) -> list[CaseResult]:
    root = out / "cases"
    root.mkdir(parents=True, exist_ok=True)
    results: dict[str, CaseResult] = {}
    for case in sweep.cases:
        found = _finished(root / case.key, case, on_notice)
        if found is not None:
            results[case.name] = found
    began, total = clock.monotonic(), len(sweep.cases)

    def progress():
        if on_progress is not None:
            failed = sum(r.status != "ok" for r in results.values())
            on_progress(len(results), total, failed, clock.monotonic() - began)

    progress()
    todo = [c for c in sweep.cases if c.name not in results]
    if todo:
        with contextlib.nullcontext(pool()) if pool is not None else executor(workers, scheduler) as ex:
            futures = {ex.submit(run_case, str(sweep.base), c.assignments, sweep.backend,
                                 str(fmu_dir) if fmu_dir else None): c for c in todo}
            for f in cf.as_completed(futures):
                case = futures[f]
                try:
                    outcome = f.result()
                except BrokenProcessPool:
                    raise WorkerLost(f"{sweep.path}: a worker process ended in the middle of the sweep (killed or "
                                     f"out of memory), {len(sweep.cases) - len(results)} cases unfinished; the "
                                     f"{len(results)} finished cases are kept in {root}: run the same command again "
                                     "to resume") from None
                results[case.name] = _store(root / case.key, case, outcome)
                progress()
    return [results[c.name] for c in sweep.cases]
