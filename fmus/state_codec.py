"""FMU states of the python flavour as JSON-able structures: no pickle, exact for floats (repr
round-trips; NaN and Inf use Python json's literals). Tagged dicts keep what JSON would lose:
tuples, arrays, keys that are not plain strings. A host may hand a serialized state to another
process or machine, so decoding builds nothing but numbers, strings, containers and numpy arrays.
"""
from __future__ import annotations

import numpy as np


def encode(x):
    """A block state (numbers, strings, lists, tuples, dicts, numpy arrays) -> what json.dumps takes."""
    if x is None or type(x) in (bool, int, float, str):
        return x
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x)
    if isinstance(x, np.ndarray):
        if x.dtype.kind not in "biuf":
            raise TypeError(f"cannot encode an array of dtype {x.dtype} in an FMU state")
        return {"__ndarray__": x.ravel().tolist(), "dtype": x.dtype.str, "shape": list(x.shape)}
    if isinstance(x, list):
        return [encode(i) for i in x]
    if isinstance(x, tuple):
        return {"__tuple__": [encode(i) for i in x]}
    if isinstance(x, dict):
        if all(isinstance(k, str) and not k.startswith("__") for k in x):
            return {k: encode(v) for k, v in x.items()}
        return {"__items__": [[encode(k), encode(v)] for k, v in x.items()]}
    raise TypeError(f"cannot encode a {type(x).__name__} in an FMU state; use numbers, strings, "
                    "lists, tuples, dicts or numpy arrays")


def decode(x):
    """What json.loads gave for an encoded state -> the state, with its tuples, arrays and keys."""
    if isinstance(x, list):
        return [decode(i) for i in x]
    if not isinstance(x, dict):
        return x
    if "__ndarray__" in x:
        return np.array(x["__ndarray__"], dtype=np.dtype(x["dtype"])).reshape(x["shape"])
    if "__tuple__" in x:
        return tuple(decode(i) for i in x["__tuple__"])
    if "__items__" in x:
        return {decode(k): decode(v) for k, v in x["__items__"]}
    return {k: decode(v) for k, v in x.items()}
