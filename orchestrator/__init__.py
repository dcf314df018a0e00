"""Co-simulation master for the quadload FMUs, in thin layers (each its own module):

    scenario.py      TOML scenario file -> checked Scenario (form only)
    naming.py        global signal names, the default connection rule's key
    structure.py     system structure: instances, start values, connections, order, checks
    backends/        where instances live: fmu (FMPy FMU2Slave) or direct (blocks in process)
    algorithm.py     the master: initialisation, multi-rate stepping, Gauss-Seidel or Jacobi
    manipulators.py  overrides of inputs; observers.py, results.py, progress.py: watching a run
    run.py           one run, results folder and summary; cli.py: the `quadload` command
It knows nothing of physics: models are names, variables and numbers.
"""
from .errors import ScenarioError, SimulationError
from .run import RunResult, run_scenario

__all__ = ["RunResult", "ScenarioError", "SimulationError", "run_scenario"]
