"""FMPy's validate_fmu, quicker where the suite repeats it: its variable-name check parses every name with
a grammar (about 5 ms a name, 1.5 s for a Plant) and depends on the names alone, so it is made once per
set of names in a process; the rest of the validation (schema, units, model structure, file names) runs
for every FMU. The result is empty exactly when validate_fmu's is."""
from __future__ import annotations

import functools
import os
import zipfile
from types import SimpleNamespace

import fmpy.validation
from fmpy import read_model_description
from fmpy.model_description import ValidationError


@functools.lru_cache(maxsize=None)
def _name_problems(convention: str, variables: tuple[tuple[str, int], ...]) -> tuple[str, ...]:
    md = SimpleNamespace(variableNamingConvention=convention,
                         modelVariables=[SimpleNamespace(name=n, sourceline=line) for n, line in variables])
    return tuple(fmpy.validation._validate_variable_names(md))


def validate(path) -> list[str]:
    """The problems FMPy's validation finds in the FMU at `path` (a list, empty for none)."""
    if not hasattr(fmpy.validation, "_validate_variable_names"):   # another FMPy: its own, whole
        return fmpy.validation.validate_fmu(str(path))
    path = str(path)
    problems = []
    if os.path.isfile(path):
        with zipfile.ZipFile(path) as z:
            problems += [f'The file path "{f.orig_filename}" contains a backslash.' for f in z.filelist
                         if "\\" in f.orig_filename]
    try:
        md = read_model_description(path, validate=True, validate_variable_names=False, validate_model_structure=True)
    except ValidationError as e:
        return problems + list(e.problems)
    except Exception as e:  # noqa: BLE001 - as validate_fmu reports it
        return problems + [str(e)]
    return problems + list(_name_problems(md.variableNamingConvention,
                                          tuple((v.name, v.sourceline) for v in md.modelVariables)))
