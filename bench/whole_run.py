"""One run in a process of its own, for bench.run's runtime section:

    python -m bench.whole_run SCENARIO BACKEND [KEY=VALUE ...]

runs the scenario (results into a temporary folder) and prints one JSON line: status, error, the
simulated time reached and the run's timings (orchestrator.run.RunResult.timings). The caller
times the whole process, from its start to its exit.
"""
from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path


def main(argv: list[str]) -> int:
    from orchestrator.run import run_scenario
    scenario, backend, sets = Path(argv[0]), argv[1], argv[2:]
    with tempfile.TemporaryDirectory(prefix="quadload_whole_run_") as out:
        r = run_scenario(scenario, Path(out), sets, backend)
    print(json.dumps({"status": r.status, "error": r.error, "final_time": r.summary["metrics"]["final_time"],
                      "timings": r.timings}))
    return 0 if r.status == "ok" else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
