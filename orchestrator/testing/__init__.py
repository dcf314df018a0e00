"""Tools for testing the master from outside; nothing in the orchestrator imports them.

    faults.py        chosen FMI calls fail as if the FMU had returned that status
                     (python -m orchestrator.testing.faults --fault INSTANCE.CALL[:N][=STATUS] run ...)
"""
