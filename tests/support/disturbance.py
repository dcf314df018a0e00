"""Disturbance tables: the header and the malformed tables the block and its FMU refuse alike."""
from __future__ import annotations


HEADER = "time,F1,F2,F3,M1,M2,M3\n"
BAD_TABLES = [
    (HEADER + "0,0,0,0,0,0,0\n2,1,1,1,1,1,1\n1,0,0,0,0,0,0\n", r"line 4: time 1.0 does not follow 2.0 on line 3.*increase strictly"),
    (HEADER + "0,0,0,0,0,0,0\n0,1,1,1,1,1,1\n", r"line 3: time 0.0 does not follow 0.0"),
    (HEADER + "0,0,0,0,0,0,0\n1,nan,0,0,0,0,0\n", r"line 3, column 'F1': nan is not allowed; values must be finite"),
    (HEADER + "0,0,0,0,0,inf,0\n", r"line 2, column 'M2': inf is not allowed"),
    (HEADER + "0,0,zero,0,0,0,0\n", r"line 2, column 'F2': 'zero' is not a number"),
    ("time,F1,F2,F3,M1,M2\n0,0,0,0,0,0\n", r"column 'M3' is missing; the header must name time, F1, F2, F3, M1, M2, M3"),
    ("time,F1,F2,F3,M1,M2,M3,Fz\n", r"unknown column 'Fz'.*allowed: time, F1"),
    ("time,F1,F1,F3,M1,M2,M3\n", r"column 'F1' appears twice"),
    (HEADER + "0,0,0,0,0,0\n", r"line 2 has 6 fields, the header has 7"),
    (HEADER, r"has a header but no data rows"),
    ("\n# nothing\n", r"is empty"),
]
