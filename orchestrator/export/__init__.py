"""Export a scenario for other co-simulation tools, and run the export in libcosim.

    export.py        export_scenario(): FMU copies + OspSystemStructure.xml + <name>.ssp in one folder
    fmu_copy.py      the FMUs with the scenario's start values written in
    osp.py, ssp.py   libcosim's OSP system structure; SSP 1.0 (SystemStructure.ssd in a zip)
    libcosim_run.py  run an exported OspSystemStructure.xml or .ssp in libcosimpy, as arrays
See docs/export.md.
"""
from .export import Export, export_scenario

__all__ = ["Export", "export_scenario"]
