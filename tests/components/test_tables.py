"""The one table reader (components/tables.py) on a table of other columns than the Disturbance's:
a route of waypoints (t, x, y, z), as the reader is meant to serve both."""
from __future__ import annotations

import pytest

from components.errors import ParameterError
from components.tables import read_table

COLUMNS = ("t", "x", "y", "z")


def read(tmp_path, text: str, cap: int = 1000):
    path = tmp_path / "route.csv"
    path.write_text(text)
    return read_table(str(path), COLUMNS, cap, "route.max_bytes", "route.file"), path


def test_columns_in_any_order_come_back_in_the_order_asked(tmp_path):
    rows, _ = read(tmp_path, "z, t ,y,x\n# start\n-2,0,0,0\n\n-2,15,5,10\n")
    assert rows.tolist() == [[0.0, 0.0, 0.0, -2.0], [15.0, 10.0, 5.0, -2.0]]


@pytest.mark.parametrize("text, said", [
    ("t,x,y,z\n0,0,0,0\n0,1,1,1\n", "line 3: its t does not follow line 2's; t must increase strictly"),
    ("t,x,y\n0,0,0\n", "column 'z' is missing; the header must name t, x, y, z (any order)"),
    ("t,x,y,z,secret\n", "field 5 of the header is not a column name; allowed: t, x, y, z"),
    ("t,x,y,z\n0,0,0,secret\n", "line 2, column 'z': not a number"),
])
def test_a_bad_route_names_the_parameter_the_file_the_line_and_the_column(tmp_path, text, said):
    with pytest.raises(ParameterError) as e:
        read(tmp_path, text)
    path = tmp_path / "route.csv"
    assert str(e.value) == f"parameter 'route.file': {path}: {said}" and "secret" not in str(e.value)


def test_the_cap_is_named_by_the_parameter_that_sets_it(tmp_path):
    with pytest.raises(ParameterError) as e:
        read(tmp_path, "t,x,y,z\n0,0,0,0\n", cap=10)
    assert str(e.value).endswith("cannot be read as a CSV table (16 bytes, more than route.max_bytes = 10)")
