"""Disturbance tables: the header and the malformed tables the block and its FMU refuse alike."""
from __future__ import annotations


HEADER = "time,F1,F2,F3,M1,M2,M3\n"
BAD_TABLES = [
    (HEADER + "0,0,0,0,0,0,0\n2,1,1,1,1,1,1\n1,0,0,0,0,0,0\n", r"line 4: its time does not follow line 3's; time must increase strictly"),
    (HEADER + "0,0,0,0,0,0,0\n0,1,1,1,1,1,1\n", r"line 3: its time does not follow line 2's"),
    (HEADER + "0,0,0,0,0,0,0\n1,nan,0,0,0,0,0\n", r"line 3, column 'F1': not a finite number; values must be finite"),
    (HEADER + "0,0,0,0,0,inf,0\n", r"line 2, column 'M2': not a finite number"),
    (HEADER + "0,0,zero,0,0,0,0\n", r"line 2, column 'F2': not a number"),
    ("time,F1,F2,F3,M1,M2\n0,0,0,0,0,0\n", r"column 'M3' is missing; the header must name time, F1, F2, F3, M1, M2, M3"),
    ("time,F1,F2,F3,M1,M2,M3,Fz\n", r"field 8 of the header is not a column name; allowed: time, F1"),
    ("time,F1,F1,F3,M1,M2,M3\n", r"column 'F1' appears twice"),
    (HEADER + "0,0,0,0,0,0\n", r"line 2 has 6 fields, the header has 7"),
    (HEADER, r"has a header but no data rows"),
    ("\n# nothing\n", r"is empty"),
]
