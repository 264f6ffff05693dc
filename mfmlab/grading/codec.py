"""A safe wire format for answers crossing the grader's process boundary.

The grader calls a student's function inside the student's kernel and gets the result back as
text. Nothing received from a kernel is ever unpickled or evaluated: values travel as JSON
whose tagged objects (``{"__ndarray__": ...}``) are rebuilt by plain constructors. numpy
arrays travel as ``.npy`` bytes read with ``allow_pickle=False``; object arrays (e.g. string
columns) element by element; pandas objects as their index, columns and column arrays.

Supported: None, bool, int, float (nan/inf too), complex, str, bytes, list, tuple, dict (any
supported keys), set, numpy arrays and scalars, pandas Series/DataFrame/Index. Anything else
raises ``TypeError`` naming the type, so a test says what to return instead.
"""
from __future__ import annotations

import base64
import io
import json
import math
from typing import Any

import numpy as np

__all__ = ["encode", "decode", "dumps", "loads", "MAX_DEPTH", "MAX_ITEMS"]

MAX_DEPTH = 64          # nesting levels
MAX_ITEMS = 5_000_000   # elements of one list / object array


def _npy(arr: np.ndarray) -> str:
    buf = io.BytesIO()
    np.save(buf, arr if arr.flags.c_contiguous else arr.copy(order="C"), allow_pickle=False)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _unnpy(text: str) -> np.ndarray:
    return np.load(io.BytesIO(base64.b64decode(text, validate=True)), allow_pickle=False)


def _float(x: float) -> Any:
    return x if math.isfinite(x) else {"__float__": repr(x)}


def encode(obj: Any, _depth: int = 0) -> Any:
    """A JSON-ready tree for ``obj``; raises ``TypeError`` for unsupported types."""
    if _depth > MAX_DEPTH:
        raise TypeError(f"value nested deeper than {MAX_DEPTH} levels")
    d = _depth + 1
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int) and not isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float) and not isinstance(obj, np.floating):
        return _float(float(obj))
    if isinstance(obj, complex):
        return {"__complex__": [_float(obj.real), _float(obj.imag)]}
    if isinstance(obj, (bytes, bytearray)):
        return {"__bytes__": base64.b64encode(bytes(obj)).decode("ascii")}
    if isinstance(obj, np.generic):
        if obj.dtype.kind == "O":
            return encode(obj.item(), d)
        return {"__npscalar__": _npy(np.asarray(obj))}
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "O" or obj.dtype.fields is not None and obj.dtype.hasobject:
            if obj.size > MAX_ITEMS:
                raise TypeError(f"object array of {obj.size} elements is too large to send")
            return {"__objarray__": {"shape": list(obj.shape), "items": [encode(x, d) for x in obj.ravel()]}}
        return {"__ndarray__": _npy(obj)}
    if isinstance(obj, (list, tuple, set, frozenset)):
        if len(obj) > MAX_ITEMS:
            raise TypeError(f"{type(obj).__name__} of {len(obj)} elements is too large to send")
        items = [encode(x, d) for x in obj]
        if isinstance(obj, list):
            return items
        return {"__tuple__": items} if isinstance(obj, tuple) else {"__set__": items}
    if isinstance(obj, dict):
        return {"__dict__": [[encode(k, d), encode(v, d)] for k, v in obj.items()]}
    pd = _pandas()
    if pd is not None:
        if isinstance(obj, pd.DataFrame):
            return {"__dataframe__": {"index": encode(obj.index, d), "columns": encode(obj.columns, d),
                                      "data": [encode(obj.iloc[:, j].to_numpy(), d) for j in range(obj.shape[1])]}}
        if isinstance(obj, pd.Series):
            return {"__series__": {"index": encode(obj.index, d), "name": encode(obj.name, d),
                                   "data": encode(obj.to_numpy(), d)}}
        if isinstance(obj, pd.Index):
            return {"__index__": {"names": encode(list(obj.names), d),
                                  "data": encode(np.asarray(obj.to_numpy()), d),
                                  "multi": isinstance(obj, pd.MultiIndex)}}
    raise TypeError(f"a value of type {type(obj).__module__}.{type(obj).__qualname__} cannot be sent to "
                    "the grader; return plain data (numbers, str, list, dict, numpy arrays, pandas objects)")


def _pandas():
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is a dependency
        return None
    return pd


def decode(tree: Any, _depth: int = 0) -> Any:
    """Rebuild a value from ``encode``'s tree using plain constructors only."""
    if _depth > MAX_DEPTH + 2:
        raise ValueError(f"encoded value nested deeper than {MAX_DEPTH} levels")
    d = _depth + 1
    if tree is None or isinstance(tree, (bool, int, float, str)):
        return tree
    if isinstance(tree, list):
        return [decode(x, d) for x in tree]
    if not isinstance(tree, dict) or len(tree) != 1:
        raise ValueError(f"malformed encoded value: {str(tree)[:80]}")
    (tag, val), = tree.items()
    if tag == "__float__":
        if val not in ("nan", "inf", "-inf"):
            raise ValueError(f"malformed float {val!r}")
        return float(val)
    if tag == "__complex__":
        return complex(decode(val[0], d), decode(val[1], d))
    if tag == "__bytes__":
        return base64.b64decode(val, validate=True)
    if tag == "__npscalar__":
        return _unnpy(val)[()]
    if tag == "__ndarray__":
        return _unnpy(val)
    if tag == "__objarray__":
        items = [decode(x, d) for x in val["items"]]
        arr = np.empty(len(items), dtype=object)
        arr[:] = items if items else []
        return arr.reshape([int(n) for n in val["shape"]])
    if tag == "__tuple__":
        return tuple(decode(x, d) for x in val)
    if tag == "__set__":
        return set(decode(x, d) for x in val)
    if tag == "__dict__":
        return {_hashable(decode(k, d)): decode(v, d) for k, v in val}
    pd = _pandas()
    if tag == "__index__":
        data, names = decode(val["data"], d), decode(val["names"], d)
        if val.get("multi"):
            return pd.MultiIndex.from_tuples([tuple(x) for x in data], names=names)
        return pd.Index(data, name=names[0] if names else None)
    if tag == "__series__":
        return pd.Series(decode(val["data"], d), index=decode(val["index"], d), name=_hashable(decode(val["name"], d)))
    if tag == "__dataframe__":
        cols = decode(val["columns"], d)
        data = [decode(x, d) for x in val["data"]]
        frame = pd.DataFrame({i: col for i, col in enumerate(data)}, index=decode(val["index"], d))
        frame.columns = cols
        return frame
    raise ValueError(f"unknown tag {tag!r} in encoded value")


def _hashable(x: Any) -> Any:
    if isinstance(x, list):
        return tuple(_hashable(v) for v in x)
    if isinstance(x, np.ndarray):
        return tuple(x.tolist())
    return x


def dumps(obj: Any) -> str:
    """``encode`` then strict JSON text."""
    return json.dumps(encode(obj), allow_nan=False, separators=(",", ":"))


def loads(text: str) -> Any:
    """Strict JSON text (no NaN literals) then ``decode``."""
    def _no_const(name: str) -> Any:
        raise ValueError(f"bare {name} in encoded value")
    return decode(json.loads(text, parse_constant=_no_const))
