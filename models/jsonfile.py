"""JSON files of the project (models, designs, reports): strict JSON with the non-finite floats as
strings, one clear ValueError for a missing, unparsable or malformed file, and arrays read from
nested lists with the field and the place where they are ragged named.  ``models.ts_model``
re-exports these names (their first home)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["NONFINITE", "dumps_json", "read_json", "load_json_file", "array_field"]


#: Non-finite floats are written as these strings: standard JSON has no NaN or Infinity literals,
#: and strict parsers reject Python's bare ``NaN``.  ``read_json`` turns them back into floats
#: (and still reads the bare literals of files written before).
NONFINITE = {"NaN": float("nan"), "Infinity": float("inf"), "-Infinity": float("-inf")}


def _encode_nonfinite(v):
    if isinstance(v, float) and not np.isfinite(v):
        return "NaN" if v != v else ("Infinity" if v > 0 else "-Infinity")
    if isinstance(v, dict):
        return {k: _encode_nonfinite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_encode_nonfinite(x) for x in v]
    return v


def _decode_nonfinite(v):
    if isinstance(v, str):
        return NONFINITE.get(v, v)
    if isinstance(v, dict):
        return {k: _decode_nonfinite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_decode_nonfinite(x) for x in v]
    return v


def dumps_json(obj, **kw) -> str:
    """Standard (strict) JSON: non-finite floats become the strings "NaN", "Infinity", "-Infinity"."""
    return json.dumps(_encode_nonfinite(obj), allow_nan=False, **kw)


def read_json(path: str | Path, what: str) -> dict:
    """Read a JSON file, turning a missing or unparsable file into one clear ValueError; the strings
    "NaN", "Infinity", "-Infinity" written by ``dumps_json`` come back as floats."""
    path = Path(path)
    try:
        return _decode_nonfinite(json.loads(path.read_text()))
    except FileNotFoundError:
        raise ValueError(f"{what} file {str(path)!r} does not exist") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{what} file {str(path)!r} is not valid JSON: {exc}") from None
    except RecursionError:   # '[' * 100000: the decoder's recursion limit
        raise ValueError(f"{what} file {str(path)!r} is nested too deeply to read (arrays or objects inside "
                         f"each other beyond Python's recursion limit); a {what} file nests a few levels") from None


def load_json_file(path: str | Path, what: str, from_dict):
    """``from_dict(read_json(path))``, with a malformed file's KeyError/TypeError/... turned into a
    ValueError naming the file (shared by model and design files)."""
    data = read_json(path, what)
    try:
        return from_dict(data)
    except (KeyError, TypeError, IndexError, AttributeError) as exc:
        raise ValueError(f"{what} file {str(path)!r} is malformed: {type(exc).__name__} {exc}") from None
    except RecursionError:
        raise ValueError(f"{what} file {str(path)!r} is malformed: nested too deeply") from None
    except ValueError as exc:
        if str(path) in str(exc):
            raise
        raise ValueError(f"{what} file {str(path)!r}: {exc}") from None


def _ragged(v, where: str = "") -> str:
    """Where the nested lists ``v`` stop being rectangular: "A[1] has 1 entries, A[0] has 2"
    (or "" if they are rectangular down to the numbers)."""
    if not isinstance(v, (list, tuple)) or not v:
        return ""
    lens = [len(x) if isinstance(x, (list, tuple)) else None for x in v]
    for k, n in enumerate(lens):
        if n != lens[0]:
            what = lambda n: "a number" if n is None else f"{n} entries"  # noqa: E731
            return f"{where}[{k}] has {what(n)}, {where}[0] has {what(lens[0])}"
    for k, x in enumerate(v):
        inner = _ragged(x, f"{where}[{k}]")
        if inner:
            return inner
    return ""


def array_field(name: str, value) -> np.ndarray:
    """``value`` (a field ``name`` of a model or design file) as a float array; ValueError naming
    the field and where it is ragged or not a number."""
    try:
        return np.array(value, dtype=float)
    except (ValueError, TypeError) as exc:
        where = _ragged(value, name) if isinstance(value, (list, tuple)) else ""
        why = f"{where}" if where else " ".join(str(exc).split())[:120]
        raise ValueError(f"{name} is not a rectangular array of numbers: {why}") from None
