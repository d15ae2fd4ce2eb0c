"""models.io: what the testbed writes over, with which mode, and what an error leaves behind
(issue 13 items 2, 3, 5 and the standard-JSON rule)."""
from __future__ import annotations

import errno
import json
import os
import stat
import subprocess
import sys

import pytest

from tsfuzzy.models import io
from tsfuzzy.models.io import StagingDir, UnsafeTarget, atomic_write, check_file_target, write_json


def _strict_load(text: str):
    def bad(name):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=bad)


@pytest.fixture
def umask022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def test_special_files_and_directories_are_refused_before_anything_is_written(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(UnsafeTarget, match=r"pipe.*a FIFO, not a regular file"):
        with atomic_write(fifo) as fh:
            fh.write("x")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    with pytest.raises(UnsafeTarget, match="a directory"):
        write_json(tmp_path, {"a": 1})
    # a device node is refused by the check alone (nothing is opened or renamed)
    with pytest.raises(UnsafeTarget, match="/dev/null: it is a character device"):
        check_file_target("/dev/null")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]


def test_symlinks_are_written_through_and_stay_links(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    write_json(link, {"v": 2})
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert json.loads(real.read_text()) == {"v": 2}
    # a link to a special file is refused like the file itself
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "to_fifo").symlink_to(tmp_path / "fifo")
    with pytest.raises(UnsafeTarget, match="FIFO"):
        write_json(tmp_path / "to_fifo", {})


def test_new_files_and_folders_get_the_umask_mode_existing_files_keep_theirs(tmp_path, umask022):
    write_json(tmp_path / "new.json", {"a": 1})
    assert stat.S_IMODE(os.stat(tmp_path / "new.json").st_mode) == 0o644   # mkstemp alone: 0600
    old = tmp_path / "private.json"
    old.write_text("{}")
    os.chmod(old, 0o600)
    write_json(old, {"b": 2})
    assert stat.S_IMODE(os.stat(old).st_mode) == 0o600
    with StagingDir(tmp_path / "run") as st:
        st.path("metrics.json").write_text("{}")
    assert stat.S_IMODE(os.stat(tmp_path / "run").st_mode) == 0o755      # mkdtemp alone: 0700


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EROFS])
def test_disk_full_or_read_only_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch, code):
    target = tmp_path / "design.json"
    target.write_text('{"old": true}')

    def fail(fd):
        raise OSError(code, os.strerror(code))
    monkeypatch.setattr(io.os, "fsync", fail)
    with pytest.raises(OSError) as ex:
        write_json(target, {"new": True})
    assert ex.value.errno == code and ex.value.filename == str(target)      # the message names the file
    assert target.read_text() == '{"old": true}'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.json"]


def test_written_json_is_standard(tmp_path):
    p = write_json(tmp_path / "m.json", {"a": float("nan"), "b": [float("inf"), -float("inf"), 1.5]})
    assert _strict_load(p.read_text()) == {"a": "NaN", "b": ["Infinity", "-Infinity", 1.5]}
    from tsfuzzy.models.ts_model import dumps_json, read_json

    assert io.dumps_json is not dumps_json and io.dumps_json({"x": float("nan")}) == dumps_json({"x": float("nan")})
    d = read_json(p, "metrics")
    assert d["a"] != d["a"] and d["b"][:2] == [float("inf"), -float("inf")]


def test_a_rerun_replaces_the_whole_folder(tmp_path):
    out = tmp_path / "run"
    with StagingDir(out) as st:
        for n in ("metrics.json", "trajectory.npz", "trajectory.png"):
            st.path(n).write_text(n)
    with StagingDir(out) as st:          # e.g. --no-plot: no trajectory.png this time
        st.path("metrics.json").write_text("second")
        st.path("trajectory.npz").write_text("second")
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "trajectory.npz"]
    assert (out / "metrics.json").read_text() == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]       # no staging or backup folder left


def test_folders_with_other_content_and_non_folders_are_refused(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    (home / "notes.txt").write_text("mine")
    (home / "metrics.json").write_text("{}")
    with pytest.raises(UnsafeTarget, match=r"refusing to replace .*home: it holds notes.txt"):
        StagingDir(home)
    sub = tmp_path / "sub"
    (sub / "deeper").mkdir(parents=True)
    with pytest.raises(UnsafeTarget, match="deeper/"):
        StagingDir(sub)
    (tmp_path / "file").write_text("x")
    with pytest.raises(UnsafeTarget, match="it is not a regular file|it is"):
        StagingDir(tmp_path / "file")
    assert (home / "notes.txt").read_text() == "mine"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".partial")]


def test_a_symlinked_output_folder_is_written_through(tmp_path):
    real = tmp_path / "real"
    with StagingDir(real) as st:
        st.path("summary.json").write_text("1")
    link = tmp_path / "link"
    link.symlink_to(real)
    with StagingDir(link) as st:
        st.path("results.csv").write_text("2")
    assert link.is_symlink() and sorted(p.name for p in real.iterdir()) == ["results.csv"]


def test_staging_folders_of_dead_processes_are_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    stale = tmp_path / f".run.{dead}.abc.partial"
    stale.mkdir()
    (stale / "results.csv").write_text("half")
    mine = tmp_path / f".run.{os.getpid()}.xyz.partial"     # a live process's (this one's): kept
    mine.mkdir()
    with StagingDir(tmp_path / "run") as st:
        st.path("results.csv").write_text("full")
    assert not stale.exists() and mine.exists()


def test_interrupt_aborts_the_staging_folder_and_records_nothing(tmp_path):
    before = io.written()
    with pytest.raises(KeyboardInterrupt):
        with StagingDir(tmp_path / "run") as st:
            st.path("results.csv").write_text("half")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == [] and io.written() == before


# ----------------------------------------------------------------- issue 21, items 5, 12
def test_staging_leaks_no_scandir_iterator(tmp_path):
    """StagingDir read the output folder with a bare os.scandir (``any(os.scandir(...))`` stops
    early and leaves the iterator open: a ResourceWarning when it is collected)."""
    import gc
    import warnings

    out = tmp_path / "run"
    out.mkdir()
    (out / "metrics.json").write_text("{}")            # an earlier run: replaced
    empty = tmp_path / "empty"
    empty.mkdir()                                       # an empty folder: becomes the staged one
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for target in (out, empty):
            with StagingDir(target) as st:
                st.write_json("metrics.json", {"a": 1})
        gc.collect()
    assert [str(w.message) for w in caught if issubclass(w.category, ResourceWarning)] == []
    assert json.loads((out / "metrics.json").read_text()) == {"a": 1}


def test_a_report_with_run_subfolders_is_replaced_as_a_whole(tmp_path):
    """scripts/reproduce.py: report files at the top, item figure folders (rollout folders)
    inside; a rerun replaces the whole report, a folder with anything else is refused."""
    out = tmp_path / "rep"
    with StagingDir(out, outputs=("report.md",), folders=("*",)) as st:
        st.path("report.md").write_text("one")
        with StagingDir(st.path("fig_a")) as inner:        # an item's rollout inside the staged report
            inner.write_json("metrics.json", {})
    assert sorted(p.name for p in out.iterdir()) == ["fig_a", "report.md"]
    # the inner folder was not complete when it was committed (its parent was staged): never "kept"
    assert not [w for w in io.written() if ".partial" in w] and str(out) in io.written()
    with StagingDir(out, outputs=("report.md",), folders=("*",)) as st:
        st.path("report.md").write_text("two")
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]               # fig_a went with the old report
    (out / "mine").mkdir()
    (out / "mine" / "notes.txt").write_text("x")
    with pytest.raises(UnsafeTarget, match=r"it holds mine/notes.txt, which no testbed run writes"):
        StagingDir(out, outputs=("report.md",), folders=("*",))
    assert (out / "mine" / "notes.txt").read_text() == "x"
