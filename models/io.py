"""File writing shared by every layer: JSON-ready values, atomic files and staged folders.

Every file the testbed writes goes through :func:`atomic_write` (one file) or
:class:`StagingDir` (a folder of files that appear together), so an error or an interrupt
never leaves a half-written result behind.  numpy only.

Guarantees (README "Scripts", bad input):

* nothing is written over a path that is not a regular file (a device such as ``/dev/full``,
  a FIFO, a socket, a directory): :class:`UnsafeTarget` (a ValueError) before anything is
  written;
* a symbolic link is written *through*, deliberately: the file (or folder) it points to is
  replaced and the link stays (:func:`resolve_target`);
* files and folders get the normal mode of the process's umask (0644 / 0755 under umask 022;
  ``tempfile`` alone would give 0600 / 0700), an existing file keeps its mode;
* an ``OSError`` while writing (disk full, read-only file system) removes the temporary file
  and propagates: the target is untouched;
* a folder holds exactly one run: :class:`StagingDir` replaces an earlier run of the testbed
  as a whole (two renames; an interrupt between them rolls back), and refuses a folder that
  holds anything else.
"""
from __future__ import annotations

import fnmatch
import math
import os
import shutil
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator

import numpy as np

__all__ = ["to_jsonable", "atomic_write", "write_json", "dumps_json", "StagingDir", "UnsafeTarget",
           "resolve_target", "check_file_target", "RUN_OUTPUTS", "normal_mode", "written", "naming"]

_WRITTEN: list[str] = []


def written() -> list[str]:
    """Files and folders this process has completed so far (through :func:`atomic_write` or
    :meth:`StagingDir.commit`; not the files inside a staging folder) -- what an interrupt keeps."""
    return list(_WRITTEN)

#: File names a testbed run writes into its output folder (:class:`StagingDir` replaces a folder
#: that holds only these; anything else makes it refuse).
RUN_OUTPUTS = ("metrics.json", "trajectory.npz", "trajectory.png", "results.csv", "summary.json",
               "heatmap_*.png", "design.json", "*.mp4")


class UnsafeTarget(ValueError):
    """The output path is something the testbed will not write over."""


def dumps_json(obj, **kw) -> str:
    """Standard JSON (no bare NaN/Infinity): :func:`models.ts_model.dumps_json`."""
    from .ts_model import dumps_json as _dumps

    return _dumps(obj, **kw)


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


def _umask() -> int:
    old = os.umask(0o022)
    os.umask(old)
    return old


def normal_mode(directory: bool = False) -> int:
    """The mode ``open()`` / ``mkdir()`` would give a new file / folder under the current umask."""
    return (0o777 if directory else 0o666) & ~_umask()


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def resolve_target(path: str | Path) -> Path:
    """The path a write to ``path`` replaces: ``path`` itself, or for a symbolic link the file it
    points to (followed on purpose, so the link keeps working; a dangling link's target is
    created)."""
    p = Path(path)
    if p.is_symlink():
        return Path(os.path.realpath(p))
    return p


def _check_file_target(path: Path, shown: str) -> os.stat_result | None:
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    if not stat.S_ISREG(st.st_mode):
        raise UnsafeTarget(f"refusing to write {shown}: it is {_kind(st.st_mode)}, not a regular file")
    return st


@contextmanager
def naming(path: str | Path) -> Iterator[None]:
    """Re-raise an OSError of the block that names no file (``write()`` failing with ENOSPC,
    EFBIG, EROFS, ...) as the same error naming ``path``: one-line messages say which file."""
    try:
        yield
    except OSError as exc:
        if exc.filename is None and exc.errno is not None:
            raise type(exc)(exc.errno, exc.strerror or str(exc), str(path)) from None
        raise


def check_file_target(path: str | Path) -> Path:
    """The path a file write to ``path`` replaces (:func:`resolve_target`); UnsafeTarget if that
    exists and is not a regular file.  For writers that do their own temporary-file dance."""
    target = resolve_target(path)
    _check_file_target(target, str(path))
    return target


@contextmanager
def atomic_write(path: str | Path, mode: str = "w") -> Iterator[Any]:
    """Write to a temporary file next to ``path`` and rename it over ``path`` on success only
    (module docstring: no special files, symlinks written through, the umask's mode, nothing
    half-written on an error or an interrupt)."""
    shown = str(path)
    target = resolve_target(path)
    st = _check_file_target(target, shown)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, stat.S_IMODE(st.st_mode) if st is not None else normal_mode())
        os.close(fd)
        fd = -1
        with naming(shown), open(tmp, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        _check_file_target(target, shown)  # nothing special appeared meanwhile
        os.replace(tmp, target)
        if not _inside_staging(target):
            _WRITTEN.append(shown)
    except BaseException:
        if fd >= 0:
            os.close(fd)
        if os.path.lexists(tmp):
            os.unlink(tmp)
        raise


def _inside_staging(path: Path) -> bool:
    """Whether ``path`` lies in a staging folder (a ``.partial`` folder of :class:`StagingDir`):
    it is not complete until that folder is committed."""
    return any(p.name.endswith(".partial") for p in Path(path).parents)


def write_json(path: str | Path, obj: Any, indent: int | None = 1) -> Path:
    """``obj`` as standard JSON (:func:`dumps_json`), atomically (:func:`atomic_write`)."""
    text = dumps_json(obj, indent=indent)
    with atomic_write(path) as fh:
        fh.write(text)
    return Path(path)


@contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT/SIGTERM (delivered on exit from the block) where the platform allows it."""
    import signal
    import threading

    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not threading.main_thread():
        yield
        return
    sigs = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale(parent: Path, name: str) -> None:
    """Staging/backup folders ``.<name>.<pid>.*`` of processes that no longer run (killed by
    SIGKILL or a power cut, so their own clean-up never ran)."""
    try:
        entries = list(parent.iterdir())
    except OSError:
        return
    pre = f".{name}."
    for e in entries:
        n = e.name
        if not n.startswith(pre) or not (n.endswith(".partial") or n.endswith(".old")):
            continue
        pid = n[len(pre):].split(".", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)) and e.is_dir() \
                and not e.is_symlink():
            shutil.rmtree(e, ignore_errors=True)


class StagingDir:
    """Files written into a hidden ``.<name>.<pid>.*.partial`` folder next to ``out_dir``
    appear in ``out_dir`` together on :meth:`commit`; :meth:`abort` removes them.

    ``out_dir`` holds exactly one run afterwards: if it does not exist or is empty it becomes
    the staged folder; if it holds an earlier run (only file names matching ``outputs``, by
    default :data:`RUN_OUTPUTS`; and subfolders whose names match ``folders`` holding only
    such files or :data:`RUN_OUTPUTS`, for a run that writes runs into subfolders, as
    ``scripts/reproduce.py`` does) it is replaced as a whole; anything else -- a folder with
    other files or subfolders, or a path that is not a folder -- raises :class:`UnsafeTarget`
    here, before any work is done.  A symbolic link to a folder is followed (the folder it
    points to is replaced).

    Also a context manager: ``with StagingDir(out) as st: ... st.path("a.csv") ...`` commits on
    normal exit and aborts on any exception (KeyboardInterrupt included).
    """

    def __init__(self, out_dir: str | Path, outputs: Iterable[str] = RUN_OUTPUTS, folders: Iterable[str] = ()):
        self.shown = str(out_dir)
        self.outputs = tuple(outputs)
        self.folders = tuple(folders)
        self.out = resolve_target(out_dir)
        self._check_out()
        self.out.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale(self.out.parent, self.out.name)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.{os.getpid()}.", suffix=".partial",
                                         dir=self.out.parent))
        self.files: list[Path] = []

    def _check_out(self) -> bool:
        """True if ``out`` exists (a folder we may replace); UnsafeTarget otherwise."""
        try:
            st = os.stat(self.out)
        except FileNotFoundError:
            return False
        if not stat.S_ISDIR(st.st_mode):
            raise UnsafeTarget(f"refusing to write the folder {self.shown}: it is {_kind(st.st_mode)}")
        foreign = self._foreign(self.out, self.outputs, self.folders)
        if foreign:
            raise UnsafeTarget(
                f"refusing to replace {self.shown}: it holds {', '.join(sorted(foreign)[:3])}"
                f"{', ...' if len(foreign) > 3 else ''}, which no testbed run writes; choose another --out "
                f"or empty it (an earlier run's folder is replaced as a whole)")
        return True

    @staticmethod
    def _foreign(folder: Path, outputs: tuple, folders: tuple, prefix: str = "") -> list[str]:
        """The entries of ``folder`` no testbed run of this kind writes (module docstring)."""
        out = []
        with os.scandir(folder) as it:
            entries = list(it)
        for e in entries:
            if e.is_file(follow_symlinks=False) and any(fnmatch.fnmatchcase(e.name, p) for p in outputs):
                continue
            if e.is_dir(follow_symlinks=False) and any(fnmatch.fnmatchcase(e.name, p) for p in folders):
                inner = StagingDir._foreign(Path(e.path), outputs + RUN_OUTPUTS, (), prefix + e.name + "/")
                if not inner:
                    continue
                out.extend(inner)
                continue
            out.append(prefix + e.name + ("/" if e.is_dir(follow_symlinks=False) else ""))
        return out

    def path(self, name: str) -> Path:
        """Where to write file ``name`` now (it moves to ``out_dir / name`` on commit)."""
        return self.tmp / name

    def naming(self, name: str):
        """Context: an OSError of the block names ``out_dir / name`` (:func:`naming`)."""
        return naming(Path(self.shown) / name)

    def write_json(self, name: str, obj: Any, indent: int | None = 1) -> Path:
        """Stage ``obj`` as standard JSON (:func:`dumps_json`) under ``name``."""
        text = dumps_json(obj, indent=indent)
        with self.naming(name), open(self.path(name), "w") as fh:
            fh.write(text)
        return self.path(name)

    def commit(self) -> list[Path]:
        """Make the staged folder ``out_dir`` (replacing an earlier run there)."""
        os.chmod(self.tmp, normal_mode(directory=True))
        exists = self._check_out()
        if exists:
            with os.scandir(self.out) as it:
                empty = next(it, None) is None
        if exists and empty:
            try:
                os.rmdir(self.out)
                exists = False
            except OSError:  # a mount point, or a folder we may not remove: fill it instead
                for p in sorted(self.tmp.iterdir()):
                    os.replace(p, self.out / p.name)
                shutil.rmtree(self.tmp, ignore_errors=True)
                self.files = sorted(self.out.iterdir())
                self._record()
                return self.files
        if not exists:
            os.rename(self.tmp, self.out)
        else:
            old = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.{os.getpid()}.", suffix=".old",
                                        dir=self.out.parent))
            os.rmdir(old)
            with _signals_held():  # no interrupt between the two renames
                os.rename(self.out, old)
                try:
                    os.rename(self.tmp, self.out)
                except BaseException:
                    os.rename(old, self.out)
                    raise
            shutil.rmtree(old, ignore_errors=True)
        self.files = sorted(self.out.iterdir())
        self._record()
        return self.files

    def _record(self) -> None:
        """Count the folder as complete (:func:`written`) unless it lies in another staging
        folder, which is not complete yet."""
        if not _inside_staging(self.out):
            _WRITTEN.append(self.shown)

    def abort(self) -> None:
        shutil.rmtree(self.tmp, ignore_errors=True)

    def __enter__(self) -> "StagingDir":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            try:
                self.commit()
            except BaseException:
                self.abort()
                raise
        else:
            self.abort()
