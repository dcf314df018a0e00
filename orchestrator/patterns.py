"""Name patterns: '*' stands for any text (brackets and dots are literal), e.g. 'plant.cable[*].q[*]'.

A pattern's '*'s capture what they matched, so a template can reuse them in order:
'quad.*' -> 'quad[{index}].*' maps 'quad.R[1,2]' of instance index 3 to 'quad[3].R[1,2]'.
"""
from __future__ import annotations

import functools
import re


@functools.lru_cache(maxsize=None)
def compile_pattern(pattern: str) -> re.Pattern:
    return re.compile("(.*?)".join(re.escape(part) for part in pattern.split("*")) + r"\Z")


def is_pattern(text: str) -> bool:
    return "*" in text


def match(pattern: str, name: str) -> tuple[str, ...] | None:
    """The captured texts if `name` matches `pattern` entirely, else None."""
    m = compile_pattern(pattern).match(name)
    return m.groups() if m else None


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
