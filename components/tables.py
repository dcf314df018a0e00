"""The one reader of CSV tables: a header naming the columns in any order, one row per line after it,
every value a finite number, the first column strictly increasing; blank lines and '#' lines skipped.
The Disturbance's gust table is one, a route of waypoints another; the C models read tables with
components/native/models/table.c, in the same words.

A table file is untrusted input (text_file.py): a scenario may name any file a user can read, and
the message of a bad one ends up in the run's summary, so messages quote nothing of the file but the
column names it is to have.
"""
from __future__ import annotations

import csv
import io
import math

import numpy as np

from .errors import ParameterError
from .text_file import FileRefused, read_file


def read_table(path: str, columns: tuple[str, ...], max_bytes: int, cap_name: str, param: str) -> np.ndarray:
    """Rows of `columns` in their order, from the file `path` of at most `max_bytes` (the limit the
    parameter `cap_name` sets); a ParameterError of `param` naming the file, line and column otherwise."""
    def bad(msg):
        return ParameterError(param, f"{path}: {msg}")

    try:
        text = read_file(path, max_bytes, cap_name).decode("utf-8")
        lines = [(i, row) for i, row in enumerate(csv.reader(io.StringIO(text, newline="")), 1)
                 if row and any(x.strip() for x in row) and not row[0].lstrip().startswith("#")]
    except FileRefused as e:
        raise bad(f"cannot be read as a CSV table ({e.reason})") from None
    except UnicodeDecodeError as e:
        raise bad(f"cannot be read as a CSV table (not UTF-8 text: byte {e.start} is invalid)") from None
    except csv.Error as e:
        raise bad(f"cannot be read as a CSV table ({e})") from None
    names = ", ".join(columns)
    if not lines:
        raise bad(f"is empty; it needs a header naming {names}")
    header = [x.strip() for x in lines[0][1]]
    for k, name in enumerate(header, 1):
        if name not in columns:
            raise bad(f"field {k} of the header is not a column name; allowed: {names}")
        if header.count(name) > 1:
            raise bad(f"column {name!r} appears twice in the header")
    for name in columns:
        if name not in header:
            raise bad(f"column {name!r} is missing; the header must name {names} (any order)")
    order = [header.index(name) for name in columns]
    rows = []
    for line, row in lines[1:]:
        if len(row) != len(header):
            raise bad(f"line {line} has {len(row)} fields, the header has {len(header)}")
        vals = []
        for name, k in zip(columns, order):
            try:
                x = float(row[k])
            except ValueError:
                raise bad(f"line {line}, column {name!r}: not a number") from None
            if not math.isfinite(x):
                raise bad(f"line {line}, column {name!r}: not a finite number; values must be finite")
            vals.append(x)
        if rows and not vals[0] > rows[-1][1][0]:
            raise bad(f"line {line}: its {columns[0]} does not follow line {rows[-1][0]}'s; {columns[0]} must "
                      "increase strictly")
        rows.append((line, vals))
    if not rows:
        raise bad("has a header but no data rows")
    return np.array([r for _, r in rows])
