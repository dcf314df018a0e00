"""tests/support/validation.py's validate against FMPy's validate_fmu: both empty for a good FMU, and each
problem (a bad variable name, a bad unit, a schema violation, a backslash in a path) found by both."""
from __future__ import annotations

import zipfile

import pytest
from fmpy.validation import validate_fmu

from support.validation import validate

GOOD = "ToyIntegrator"


def rewritten(src, dest, edit=lambda text: text, extra=None):
    """A copy of the FMU `src` with its modelDescription edited, and optionally one more entry."""
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dest, "w") as out:
        for i in z.infolist():
            data = z.read(i)
            out.writestr(i, edit(data.decode()).encode() if i.filename == "modelDescription.xml" else data)
        if extra:
            out.writestr(extra, b"")
    return dest


BROKEN = {
    "name": lambda t: t.replace('name="gain"', 'name="2gain"'),
    "unit": lambda t: t.replace('<Real unit="1" start="1.0" />', '<Real unit="N" start="1.0" />'),
    "schema": lambda t: t.replace('causality="parameter" description="factor', 'causality="knob" description="factor'),
}


def test_a_good_fmu_has_no_problem_in_either(registered_fmus):
    fmu = registered_fmus / f"{GOOD}.fmu"
    assert validate(fmu) == validate_fmu(str(fmu)) == []


@pytest.mark.parametrize("what", BROKEN)
def test_each_problem_is_found_as_fmpy_finds_it(registered_fmus, tmp_path, what):
    fmu = rewritten(registered_fmus / f"{GOOD}.fmu", tmp_path / f"{what}.fmu", BROKEN[what])
    assert validate(fmu) == validate_fmu(str(fmu)) != []


def test_a_bad_name_is_found_again_in_another_fmu_with_the_same_names(registered_fmus, tmp_path):
    """The name check made once per set of names: a second FMU with those names reports it too."""
    first = rewritten(registered_fmus / f"{GOOD}.fmu", tmp_path / "a.fmu", BROKEN["name"])
    second = rewritten(registered_fmus / f"{GOOD}.fmu", tmp_path / "b.fmu",
                       lambda t: BROKEN["name"](t).replace('start="0.0"', 'start="1.0"', 1))
    assert validate(first) == validate(second) == validate_fmu(str(second)) != []


def test_a_backslash_in_a_path_is_a_problem(registered_fmus, tmp_path):
    fmu = rewritten(registered_fmus / f"{GOOD}.fmu", tmp_path / "slash.fmu", extra="resources\\x.txt")
    assert validate(fmu) == validate_fmu(str(fmu)) != []
