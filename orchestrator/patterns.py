"""Name patterns: '*' stands for any text (brackets and dots are literal), e.g. 'plant.cable[*].q[*]'.

A pattern's '*'s capture what they matched, so a template can reuse them in order:
'quad.*' -> 'quad[{index}].*' maps 'quad.R[1,2]' of instance index 3 to 'quad[3].R[1,2]'.
Each '*' takes the shortest text that lets the rest match (as the regular expression '(.*?)' would),
found without backtracking: scenario files are untrusted, and a pattern such as '*a*a*a*a*a*a*a*b'
would make a backtracking matcher take exponential time.
"""
from __future__ import annotations


def is_pattern(text: str) -> bool:
    return "*" in text


def match(pattern: str, name: str) -> tuple[str, ...] | None:
    """The captured texts if `name` matches `pattern` entirely, else None."""
    parts = pattern.split("*")
    first, last, k, n = parts[0], parts[-1], len(parts) - 1, len(name)
    if k == 0:
        return () if name == pattern else None
    if len(first) + len(last) > n or not name.startswith(first) or not name.endswith(last):
        return None
    end = n - len(last)  # where the last '*' stops
    # ok[j][p]: '*' number j (1..k) starting at p can match, with everything after it
    ok = [None] * (k + 1)
    ok[k] = [p <= end for p in range(n + 1)]
    for j in range(k - 1, 0, -1):
        part, after, row, reach = parts[j], ok[j + 1], [False] * (n + 1), False
        for p in range(n - len(part), -1, -1):
            reach = reach or (after[p + len(part)] and name.startswith(part, p))
            row[p] = reach
        ok[j] = row
    pos = len(first)
    if not ok[1][pos]:
        return None
    captures = []
    for j in range(1, k):  # the shortest text for each '*' in turn that keeps the rest possible
        part, after, e = parts[j], ok[j + 1], pos
        while not (name.startswith(part, e) and after[e + len(part)]):
            e += 1
        captures.append(name[pos:e])
        pos = e + len(part)
    captures.append(name[pos:end])
    return tuple(captures)


def fill(template: str, captures: tuple[str, ...], **fields) -> str:
    """Put the captures into the template's '*'s in order, then {field}s. The counts must agree,
    unless the template has no '*' at all (many names to one)."""
    parts = template.split("*")
    if len(parts) > 1 and len(parts) - 1 != len(captures):
        raise ValueError(f"template '{template}' has {len(parts) - 1} '*' but the pattern captured {len(captures)}")
    out = parts[0] + "".join(c + p for c, p in zip(captures, parts[1:]))
    for key, value in fields.items():
        out = out.replace("{" + key + "}", str(value))
    return out


def select(pattern: str, names) -> list[str]:
    return [n for n in names if match(pattern, n) is not None]
