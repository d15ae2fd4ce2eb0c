"""File writing shared by every layer: JSON-ready values, atomic files and staged folders.

Every file the testbed writes goes through :func:`atomic_write` (one file) or
:class:`StagingDir` (a folder of files that appear together), so an error or an interrupt
never leaves a half-written result behind.  numpy only.
"""
from __future__ import annotations

import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np

__all__ = ["to_jsonable", "atomic_write", "StagingDir"]


def to_jsonable(v: Any) -> Any:
    """Nested dicts/lists/arrays/numpy scalars -> plain JSON values; non-finite floats -> None."""
    if isinstance(v, dict):
        return {str(k): to_jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [to_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return to_jsonable(v.tolist())
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


@contextmanager
def atomic_write(path: str | Path, mode: str = "w") -> Iterator[Any]:
    """Write to a temporary file next to ``path`` and rename it over ``path`` on success only."""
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


class StagingDir:
    """Files written into a hidden ``.<name>.*.partial`` folder next to ``out_dir`` appear in
    ``out_dir`` together on :meth:`commit`; :meth:`abort` removes them.

    Also a context manager: ``with StagingDir(out) as st: ... st.path("a.csv") ...`` commits on
    normal exit and aborts on any exception (KeyboardInterrupt included).
    """

    def __init__(self, out_dir: str | Path):
        self.out = Path(out_dir)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", suffix=".partial", dir=self.out.parent))
        self.files: list[Path] = []

    def path(self, name: str) -> Path:
        """Where to write file ``name`` now (it moves to ``out_dir / name`` on commit)."""
        return self.tmp / name

    def commit(self) -> list[Path]:
        self.out.mkdir(parents=True, exist_ok=True)
        done = []
        for p in sorted(self.tmp.iterdir()):
            dst = self.out / p.name
            os.replace(p, dst)
            done.append(dst)
        shutil.rmtree(self.tmp, ignore_errors=True)
        self.files = done
        return done

    def abort(self) -> None:
        shutil.rmtree(self.tmp, ignore_errors=True)

    def __enter__(self) -> "StagingDir":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.abort()
