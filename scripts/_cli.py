"""Shared helpers of the command-line scripts: argument parsing of vectors/matrices, loading
models and designs, and the one-line error convention (message on stderr, exit status 2,
nothing half-written)."""
from __future__ import annotations

import json
import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:       # run as `python scripts/x.py` from a checkout
    sys.path.insert(0, str(ROOT))


class CLIError(Exception):
    """A user error: reported as one line, exit status 2."""


def run_main(main) -> None:
    """Call ``main()``; turn user errors into a one-line message and exit status 2."""
    from controllers.lmi import LMIError
    try:
        rc = main()
    except (CLIError, ValueError, LMIError, FileNotFoundError) as exc:
        msg = " ".join(str(exc).split())
        print(f"error: {msg}", file=sys.stderr)
        sys.exit(2)
    sys.exit(rc or 0)


def vector(text: str | None, n: int | None = None, name: str = "vector") -> np.ndarray | None:
    """'0.5,0,-0.5,0' or '[0.5, 0, -0.5, 0]' -> array."""
    if text is None:
        return None
    try:
        v = np.array(json.loads(text) if text.strip().startswith("[") else [float(s) for s in text.split(",")],
                     dtype=float).reshape(-1)
    except (ValueError, json.JSONDecodeError):
        raise CLIError(f"{name}: cannot read {text!r} as numbers (use 1,2,3 or [1,2,3])") from None
    if n is not None and v.size != n:
        raise CLIError(f"{name} needs {n} entries, got {v.size}: {text!r}")
    return v


def matrix(text: str | None, n: int, name: str) -> np.ndarray | None:
    """'25e3' -> 25e3 I; '1,2' -> diag(1, 2); '[[...]]' -> the matrix."""
    if text is None:
        return None
    try:
        if text.strip().startswith("[["):
            M = np.array(json.loads(text), dtype=float)
        else:
            v = [float(s) for s in text.split(",")]
            M = v[0] * np.eye(n) if len(v) == 1 else np.diag(v)
    except (ValueError, json.JSONDecodeError):
        raise CLIError(f"{name}: cannot read {text!r} (use a scalar, a diagonal 1,2,3 or [[...]])") from None
    if M.shape != (n, n):
        raise CLIError(f"{name} must be {n}x{n}, got shape {M.shape}")
    return M


def load_model(spec: str):
    """A library model name or a model file (JSON)."""
    from models.library import MODELS, get_model
    from models.ts_model import TSModel
    if spec in MODELS:
        return get_model(spec)
    p = Path(spec)
    if p.suffix == ".json" or p.exists():
        return TSModel.load(p)
    raise CLIError(f"unknown model {spec!r}: not a library model ({', '.join(sorted(MODELS))}) and not a file")


def load_design(path: str):
    from controllers.lmi import DesignResult
    return DesignResult.load(path)


@contextmanager
def atomic_write(path: str | Path, mode: str = "w"):
    """Write to a temporary file next to ``path`` and rename it on success only."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        with open(tmp, mode) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
