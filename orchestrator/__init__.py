"""Co-simulation master for the quadload FMUs, in thin layers (each its own module):

    scenario.py      TOML scenario file -> checked Scenario (form only)
    naming.py        global signal names, the default connection rule's key
    structure.py     system structure: instances, start values, connections, order, checks
    backends/        where instances live: fmu (FMPy FMU2Slave) or direct (blocks in process)
    algorithm.py     the master: initialisation, multi-rate stepping; coupling/: its schemes
    manipulators.py  overrides of inputs; observers.py, results.py: watching and recording a run
    run.py           one run, results folder and summary
The packages around that core build on it: study/ (sweeps and their analyses), export/ (files
for other tools; the core's `libcosim` runner, libcosim_execution.py, runs such an export), app/
(the `quadload` command, plots, figures, reports) and testing/ (fault injection). It knows nothing of physics: models are names, variables and numbers.
"""
from .errors import ScenarioError, SimulationError
from .run import RunResult, run_scenario

__all__ = ["RunResult", "ScenarioError", "SimulationError", "run_scenario"]
