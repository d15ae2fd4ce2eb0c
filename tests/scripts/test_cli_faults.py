"""The scripts under faults (issue 13 items 1, 2, 3, 4, 5, 9, 11, 14): a killed worker, signals,
special and read-only outputs, reruns into the same folder, tampered or foreign designs, values
that must be refused -- one line on stderr, a fixed exit status, nothing half-written."""
from __future__ import annotations

import errno
import importlib
import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tsfuzzy.controllers.cli import user_errors
from tsfuzzy.envs.cli import run_main

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"
LEE4 = "TSFuzzy/Lee4-v0"


def _load(name: str):
    """scripts/<name>.py, imported (tsfuzzy.scripts.<name>)."""
    return importlib.import_module(f"tsfuzzy.scripts.{name}")


rollout, evaluate, design_cli = _load("rollout"), _load("evaluate"), _load("design")


def call(capsys, mod, argv):
    """(exit status, stdout, stderr) of ``mod.main(argv)`` under the scripts' error handler."""
    with pytest.raises(SystemExit) as ex:
        run_main(lambda: mod.main([str(a) for a in argv]), user_errors())
    out, err = capsys.readouterr()
    return ex.value.code, out, err


def one_line(code, err, pattern, status=2):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == status and len(lines) == 1 and pattern in lines[0], (code, err)
    return lines[0]


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def popen(script, *args, **kw):
    """The script in a fresh interpreter, with SIGINT's default action whatever this process has (a
    test run started in the background of a shell without job control inherits SIGINT ignored, and so
    would the script: Python then installs no KeyboardInterrupt handler)."""
    return subprocess.Popen([sys.executable, str(SCRIPTS / script), *map(str, args)], cwd=str(ROOT),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint, **kw)


def _children_where(pid: int, keep) -> list[int]:
    """The child processes of ``pid`` (from /proc, no psutil) whose command line passes ``keep``."""
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids = [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            continue
        for c in kids:
            try:
                if keep(Path(f"/proc/{c}/cmdline").read_bytes()):
                    out.append(c)
            except OSError:
                pass
    return out


def children(pid: int) -> list[int]:
    """The forked worker processes of ``pid`` (children with its command line; other short-lived
    children, e.g. of library imports, are left out)."""
    try:
        me = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return []
    return _children_where(pid, lambda cmd: cmd == me)


def spawned_children(pid: int) -> list[int]:
    """The spawned worker processes of ``pid`` (multiprocessing's "spawn" start method: children
    running ``spawn_main``; its resource tracker is left out)."""
    return _children_where(pid, lambda cmd: b"spawn_main" in cmd)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (exists and is no zombie)."""
    try:
        return "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False


def wait_for(pred, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = pred()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError("timed out waiting")


def leftovers(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if p.name.endswith((".partial", ".old", ".tmp"))]


def _two_cpus():
    from tsfuzzy.models.resources import cpu_count

    return cpu_count() >= 2


#: the tests that kill one of two sweep workers need two: --workers is capped at the CPU count
needs_two_cpus = pytest.mark.skipif(not _two_cpus(), reason="needs 2 CPUs (--workers is capped at the CPU count)")


# ----------------------------------------------------------------- item 1: dead workers
@needs_two_cpus
def test_sweep_survives_a_worker_killed_with_sigkill(tmp_path):
    out = tmp_path / "sw"
    # 30 s episodes (about 2.5 s of work each on a loaded 2-core machine; 100 s took 8 s): a worker is given its
    # first episode when it is created, so 0.5 s after both exist it is surely inside one
    p = popen("evaluate.py", LEE4, "--baseline", "lqr", "--grid", "x0.0=0.1,0.2,0.3,0.4", "--t-final", "30",
              "--workers", "2", "--no-progress", "--out", out)
    try:
        kids = wait_for(lambda: len(children(p.pid)) >= 2 and children(p.pid))
        time.sleep(0.5)                      # both are inside an episode now
        os.kill(kids[0], signal.SIGKILL)
        stdout, stderr = p.communicate(timeout=120)
    finally:
        p.kill()
    assert p.returncode == 0, stderr
    assert f"worker {kids[0]} killed by signal SIGKILL during episode" in stderr and "running it again" in stderr
    lines = (out / "results.csv").read_text().splitlines()
    assert len(lines) == 5 and "failed" not in lines[0]          # the lost episode was re-run
    assert not leftovers(tmp_path) and "4 episodes in" in stdout


@needs_two_cpus
def test_reproduce_stops_with_one_line_when_a_worker_is_killed(tmp_path):
    """reproduce.py --workers 2: a worker killed with SIGKILL (out of memory, a user's kill) while it
    runs an item stops the report with one line naming the unfinished items (exit status 2), the
    other worker is stopped, and nothing is written."""
    out = tmp_path / "rep"
    p = popen("reproduce.py", "--only", "fig3.7", "thm4.5-plf-gamma2", "--workers", "2", "--out", out)
    try:
        kids = wait_for(lambda: len(spawned_children(p.pid)) >= 2 and spawned_children(p.pid))
        time.sleep(0.5)
        os.kill(kids[0], signal.SIGKILL)
        _, stderr = p.communicate(timeout=60)
    finally:
        p.kill()
    lines = stderr.strip().splitlines()
    assert p.returncode == 2 and "a worker process died" in lines[-1], stderr
    assert "unfinished items:" in lines[-1] and "nothing written" in lines[-1]
    assert not any("Traceback" in ln for ln in lines)
    assert not out.exists() and not leftovers(tmp_path)
    assert not [k for k in kids if _alive(k)]            # the other worker was stopped too


# ----------------------------------------------------------------- item 4: signals
@pytest.mark.parametrize("sig, status, line", [(signal.SIGTERM, 143, "terminated; nothing written"),
                                               (signal.SIGINT, 130, "interrupted; nothing written")])
def test_a_signal_gives_one_line_its_status_and_no_partial_folder(tmp_path, sig, status, line):
    out = tmp_path / "run"
    p = popen("rollout.py", LEE4, "--baseline", "lqr", "--t-final", "500", "--out", out)
    try:
        wait_for(lambda: leftovers(tmp_path))          # the staging folder exists: the episode runs
        time.sleep(0.3)
        p.send_signal(sig)
        _, stderr = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == status and stderr.strip() == line, stderr
    assert list(tmp_path.iterdir()) == []


@needs_two_cpus
def test_ctrl_c_on_a_parallel_sweep_is_one_line_and_stops_the_workers(tmp_path):
    p = popen("evaluate.py", LEE4, "--baseline", "lqr", "--grid", "x0.0=0.1,0.2,0.3,0.4", "--t-final", "200",
              "--workers", "2", "--no-progress", "--out", tmp_path / "sw", start_new_session=True)
    try:
        kids = wait_for(lambda: len(children(p.pid)) >= 2 and children(p.pid))
        time.sleep(0.5)
        os.killpg(p.pid, signal.SIGINT)                  # what Ctrl-C in a terminal does
        _, stderr = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 130 and stderr.strip() == "interrupted; nothing written", stderr
    wait_for(lambda: not any(Path(f"/proc/{k}").exists() for k in kids), timeout=10)
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------- item 14: argparse
def test_argparse_errors_are_one_line(tmp_path):
    r = subprocess.run([sys.executable, str(SCRIPTS / "evaluate.py"), LEE4, "--workers", "two", "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, cwd=str(ROOT))
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert r.stderr.startswith("error: argument --workers: invalid int value: 'two' (see evaluate.py --help)")
    r = subprocess.run([sys.executable, str(SCRIPTS / "rollout.py")], capture_output=True, text=True, cwd=str(ROOT))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "required: ENV_ID" in r.stderr


# ----------------------------------------------------------------- item 11: values refused
@pytest.mark.parametrize("extra, pattern", [
    (["--workers", "0"], "--workers must be a positive integer, got 0"),
    (["--workers", "-3"], "--workers must be a positive integer, got -3"),
    (["--converge-tol", "-1"], "--converge-tol must be > 0, got -1.0"),
    (["--transient", "100"], "--transient 100 s is not within the episode (duration 0.2 s)"),
    (["--transient", "nan"], "--transient must be finite, got nan"),
    (["--task-timeout", "-1"], "--task-timeout must be > 0 s, got -1.0"),
    (["--grid", "x0.1=0:1:1000", "--grid", "x0.2=0:1:200"], "= 400000 episodes, more than 100000; pass --yes"),
])
def test_evaluate_refuses_bad_values(tmp_path, capsys, extra, pattern):
    code, _, err = call(capsys, evaluate, [LEE4, "--baseline", "zero", "--grid", "x0.0=0.1,0.2", "--t-final", "0.2",
                                           *extra, "--out", tmp_path / "o"])
    one_line(code, err, pattern)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("extra, pattern", [
    (["--transient", "5", "--t-final", "1"], "--transient 5 s is not within the episode (duration 1 s)"),
    (["--converge-tol", "0"], "--converge-tol must be > 0"),
    (["--t-final", "1e9"], "the episode needs about"),
])
def test_rollout_refuses_bad_values_and_runs_that_do_not_fit_in_memory(tmp_path, capsys, extra, pattern):
    t0 = time.monotonic()
    code, _, err = call(capsys, rollout, [LEE4, "--baseline", "zero", *extra, "--out", tmp_path / "o"])
    line = one_line(code, err, pattern)
    assert time.monotonic() - t0 < 10 and list(tmp_path.iterdir()) == []
    if "memory" in line:
        assert "1e+09 s at 1 ms: 1000000000001 steps" in line and "is available" in line


# ----------------------------------------------------------------- items 2, 3: what is written over
def test_outputs_that_are_files_directories_devices_or_fifos(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("keep")
    code, _, err = call(capsys, rollout, [LEE4, "--baseline", "zero", "--t-final", "0.1", "--out", f])
    one_line(code, err, f"refusing to write the folder {f}: it is not a regular file")
    d = tmp_path / "adir"
    d.mkdir()
    code, _, err = call(capsys, rollout, [LEE4, "--baseline", "zero", "--design", d, "--out", tmp_path / "o"])
    assert code == 2          # argparse: --design and --baseline exclude each other
    code, _, err = call(capsys, rollout, [LEE4, "--design", d, "--out", tmp_path / "o"])
    one_line(code, err, f"{d}: Is a directory")
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    code, _, err = call(capsys, design_cli, ["pendulum_2rule", "stabilize", "--out", fifo])
    one_line(code, err, f"refusing to write {fifo}: it is a FIFO, not a regular file")
    if os.geteuid() == 0:      # a device node like /dev/full (1, 7), made in tmp_path
        dev = tmp_path / "full"
        os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 7))
        code, _, err = call(capsys, design_cli, ["pendulum_2rule", "stabilize", "--out", dev])
        one_line(code, err, f"refusing to write {dev}: it is a character device")
        assert stat.S_ISCHR(os.stat(dev).st_mode)
    assert f.read_text() == "keep" and not list(d.iterdir()) and not (tmp_path / "o").exists()
    assert not leftovers(tmp_path)


def test_design_file_through_a_symlink_with_the_umask_mode(tmp_path, capsys):
    real = tmp_path / "real.json"
    link = tmp_path / "d.json"
    link.symlink_to(real)
    old = os.umask(0o022)
    try:
        code, out, err = call(capsys, design_cli, ["pendulum_2rule", "stabilize", "--out", link])
    finally:
        os.umask(old)
    assert code == 0, err
    assert link.is_symlink() and stat.S_IMODE(os.stat(real).st_mode) == 0o644
    json.loads(real.read_text(), parse_constant=lambda c: pytest.fail(f"bare {c} in the design file"))


@pytest.mark.parametrize("code_", [errno.ENOSPC, errno.EROFS])
def test_disk_full_or_read_only_is_one_line_and_nothing_written(tmp_path, capsys, monkeypatch, code_):
    from tsfuzzy.models import io

    class Full:
        """A file whose writes fail like a full disk / a read-only file system."""
        def __init__(self, fh):
            self.fh = fh

        def write(self, text):
            raise OSError(code_, os.strerror(code_))

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

    monkeypatch.setattr(io, "open", lambda *a, **k: Full(open(*a, **k)), raising=False)
    code, _, err = call(capsys, rollout, [LEE4, "--baseline", "zero", "--t-final", "0.1", "--out", tmp_path / "o"])
    one_line(code, err, f"error: {tmp_path / 'o' / 'metrics.json'}: {os.strerror(code_)}")
    assert list(tmp_path.iterdir()) == []


def test_an_out_of_memory_error_is_one_line(tmp_path, capsys, monkeypatch):
    import tsfuzzy.envs.testbed as tb

    def oom(*a, **k):
        raise MemoryError("Unable to allocate 7.45 TiB for an array")
    monkeypatch.setattr(tb, "run_episode", oom)
    code, _, err = call(capsys, rollout, [LEE4, "--baseline", "zero", "--t-final", "0.1", "--out", tmp_path / "o"])
    one_line(code, err, "error: out of memory: Unable to allocate 7.45 TiB")
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------- item 5: reruns
def test_reruns_replace_the_folder_and_foreign_folders_are_refused(tmp_path, capsys):
    out = tmp_path / "run"
    base = [LEE4, "--baseline", "zero", "--t-final", "0.2", "--out", out]
    assert call(capsys, rollout, base)[0] == 0
    assert (out / "trajectory.png").exists()
    assert call(capsys, rollout, base + ["--no-plot"])[0] == 0
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "trajectory.npz"]   # no stale plot

    sw = tmp_path / "sw"
    grid = [LEE4, "--grid", "x0.0=0.1,0.2", "--t-final", "0.2", "--workers", "1", "--no-progress", "--out", sw]
    assert call(capsys, evaluate, grid[:1] + ["--baseline", "zero"] + grid[1:])[0] == 0
    assert call(capsys, evaluate, grid[:1] + ["--baseline", "lqr"] + grid[1:])[0] == 0
    assert sorted(p.name for p in sw.iterdir()) == ["heatmap_lqr.png", "results.csv", "summary.json"]

    (out / "notes.txt").write_text("mine")
    code, _, err = call(capsys, rollout, base)
    one_line(code, err, f"refusing to replace {out}: it holds notes.txt")
    assert (out / "notes.txt").read_text() == "mine" and not leftovers(tmp_path)


# ----------------------------------------------------------------- item 9: --trust-design, plant check
def test_trust_design_flag_and_the_plant_check_that_it_never_skips(tmp_path, capsys):
    from tsfuzzy.controllers.lmi import METHODS
    from tsfuzzy.models.library import get_model

    d = METHODS["stabilize"](get_model("pendulum_2rule")).to_dict()    # plant cartpole: 2 states, 1 input
    no_fp = dict(d, model_fingerprint=None)
    stripped = dict(no_fp, model={**d["model"], "meta": {k: v for k, v in d["model"]["meta"].items()
                                                         if k != "plant"}})
    paths = {}
    for name, doc in (("no_fp", no_fp), ("stripped", stripped)):
        paths[name] = tmp_path / f"{name}.json"
        paths[name].write_text(json.dumps(doc))
    run = ["--t-final", "0.1", "--no-plot", "--out", tmp_path / "o"]

    code, _, err = call(capsys, rollout, ["TSFuzzy/CartPole-v0", "--design", paths["no_fp"], *run])
    one_line(code, err, "no model fingerprint")
    code, out, err = call(capsys, rollout, ["TSFuzzy/CartPole-v0", "--design", paths["no_fp"], "--trust-design", *run])
    assert code == 0, err
    # the same size as the buck converter: the plant name is gone, the state units still differ
    code, _, err = call(capsys, rollout, ["TSFuzzy/Buck-v0", "--design", paths["stripped"], "--trust-design", *run])
    one_line(code, err, "state 1 is 'theta [rad]' in the model but in A on the plant")
    code, _, err = call(capsys, evaluate, ["TSFuzzy/Buck-v0", "--design", paths["stripped"], "--trust-design",
                                           "--grid", "x0.0=0.1", "--t-final", "0.1", "--out", tmp_path / "e"])
    one_line(code, err, "in A on the plant")
    assert "--trust-design" in rollout.build_parser().format_help()


# ================================================================= issue 21 (reliability round 3)
identify_cli, margins_cli, reproduce_cli = _load("identify"), _load("margins"), _load("reproduce")
CARTPOLE_XML = ROOT / "models" / "mjcf" / "cartpole.xml"
PEND_ID = ["--state", "q:hinge,v:hinge", "--inputs", "force"]


# ----------------------------------------------------------------- item 1: sizes checked up front
def test_identify_grid_that_would_not_fit_in_memory_is_refused_with_the_figure(tmp_path, capsys):
    """--grid 3000,3000,300 is 2.7e9 samples: before the fix the product was built as one list
    (24 GB in 63 s, then the kernel's kill); now refused at once with the estimate."""
    t0 = time.monotonic()
    code, _, err = call(capsys, identify_cli, [CARTPOLE_XML, *PEND_ID, "--domain=-0.5:0.5,-1:1", "--premise",
                                               "q:hinge:3", "--sampler", "grid", "--grid", "3000,3000,300",
                                               "--out", tmp_path / "m.json"])
    line = one_line(code, err, "the identification needs about")
    assert "(2700000000 samples x" in line and "is available: use fewer --samples or a coarser --grid" in line
    assert time.monotonic() - t0 < 10 and list(tmp_path.iterdir()) == []


def test_identify_grid_is_the_product_in_order_without_a_list_of_tuples():
    import itertools

    import numpy as np

    from tsfuzzy.models.identify.mujoco import identification_bytes, sample_count, sample_domain

    X, U = sample_domain([[0, 1], [-1, 1]], [[-2, 2]], sampler="grid", grid=[3, 2, 4])
    axes = [np.linspace(0, 1, 3), np.linspace(-1, 1, 2), np.linspace(-2, 2, 4)]
    assert np.array_equal(np.hstack([X, U]), np.array(list(itertools.product(*axes))))
    assert sample_count(3, sampler="grid", grid=[3000, 3000, 300]) == 2_700_000_000
    need, how = identification_bytes(200_000, 2, 1, 3)
    assert 1.7e9 <= need <= 3e9          # measured: 200000 grid samples of that pendulum peak at 1.9 GB


def test_workers_are_capped_at_the_cpu_count_with_a_note(tmp_path, capsys, monkeypatch):
    from tsfuzzy.envs import guards

    assert guards.cap_workers(1000, 41, cpus=2) == (2, "--workers 1000 capped at the CPU count (2)")
    assert guards.cap_workers(None, 41, cpus=2) == (2, "") and guards.cap_workers(8, 3, cpus=16) == (3, "")
    monkeypatch.setattr(guards, "cpu_count", lambda: 1)
    code, out, err = call(capsys, evaluate, [LEE4, "--baseline", "zero", "--grid", "x0.0=0.1,0.2", "--t-final", "0.1",
                                             "--workers", "1000", "--no-progress", "--out", tmp_path / "o"])
    assert code == 0, err
    assert "note: --workers 1000 capped at the CPU count (1)" in out and "with 1 worker(s)" in out
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["timing"]["workers"] == 1 and summary["timing"]["workers_requested"] == 1000


# ----------------------------------------------------------------- item 5: reproduce.py's output rules
def test_reproduce_rerun_replaces_the_report_and_refuses_a_bad_only(tmp_path, capsys):
    out = tmp_path / "rep"
    code, _, err = call(capsys, reproduce_cli, ["--only", "003-fig2", "--out", out])
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["report.json", "report.md", "seed003_fig2"]
    code, _, err = call(capsys, reproduce_cli, ["--only", "ch2-t2.1-a21", "--out", out])
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["report.json", "report.md"]     # no stale figure folder
    code, _, err = call(capsys, reproduce_cli, ["--only", "nosuch", "--out", tmp_path / "other"])
    one_line(code, err, "error: --only nosuch matches no item; ids: ")
    (out / "notes.txt").write_text("mine")
    code, _, err = call(capsys, reproduce_cli, ["--only", "ch2-t2.1-a21", "--out", out])
    one_line(code, err, f"refusing to replace {out}: it holds notes.txt")
    assert not (tmp_path / "other").exists() and not leftovers(tmp_path)


@pytest.mark.parametrize("sig, status, line", [(signal.SIGTERM, 143, "terminated; nothing written"),
                                               (signal.SIGINT, 130, "interrupted; nothing written")])
def test_reproduce_interrupted_leaves_no_folder(tmp_path, sig, status, line):
    p = popen("reproduce.py", "--only", "003-fig2", "--out", tmp_path / "rep")   # a 10 s episode
    try:
        wait_for(lambda: leftovers(tmp_path))          # the staging folder exists: an item runs
        time.sleep(1.0)
        p.send_signal(sig)
        _, stderr = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == status, stderr
    assert stderr.strip().splitlines()[-1] == line, stderr
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------- item 7: --trust-design
def test_trust_design_never_reports_a_tampered_design_as_verified(tmp_path, capsys):
    import numpy as np

    from tsfuzzy.controllers.lmi import METHODS
    from tsfuzzy.models.library import get_model

    d = METHODS["stabilize"](get_model("pendulum_2rule")).to_dict()
    d["gains"]["K"] = (np.asarray(d["gains"]["K"]) * 1e6).tolist()         # edited after verification
    path = tmp_path / "tampered.json"
    path.write_text(json.dumps(d))
    run = ["TSFuzzy/CartPole-v0", "--design", path, "--trust-design", "--t-final", "0.5", "--no-plot"]
    # |lambda| ~ 3e7 1/s: 1 ms / 21383; before the fix the step became 4.7e-8 s silently (minutes of MuJoCo)
    t0 = time.monotonic()
    code, _, err = call(capsys, rollout, [*run, "--out", tmp_path / "o"])
    line = one_line(code, err, "is finer than the automatic refinement goes (down to 0.001 s / 100)")
    assert "set the physics step (--physics-dt" in line and time.monotonic() - t0 < 20
    code, _, err = call(capsys, rollout, [*run, "--allow-coarse-step", "--out", tmp_path / "o"])
    assert code == 0, err
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["policy"]["verified"] is False
    assert doc["policy"]["integrity"].startswith("failed: the design was modified after it was verified")
    assert doc["certificate"]["applies"] is False
    assert doc["certificate"]["reasons"][0].startswith("design integrity check failed")
    assert "beyond the automatic refinement" in doc["physics_step"]["decision"]


# ----------------------------------------------------------------- items 8, 12: files and flags
def test_deeply_nested_json_design_or_model_is_one_line(tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100000 + "]" * 100000)
    code, _, err = call(capsys, rollout, [LEE4, "--design", deep, "--out", tmp_path / "o"])
    one_line(code, err, f"design file '{deep}' is nested too deeply to read")
    code, _, err = call(capsys, design_cli, [deep, "stabilize", "--out", tmp_path / "d.json"])
    one_line(code, err, f"model file '{deep}' is nested too deeply to read")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep.json"]


def test_a_ragged_model_file_names_the_matrix(tmp_path, capsys):
    from tsfuzzy.models.library import get_model

    d = get_model("pendulum_2rule").to_dict()
    d["A"][0][1] = [1.0]
    path = tmp_path / "ragged.json"
    path.write_text(json.dumps(d))
    code, _, err = call(capsys, design_cli, [path, "stabilize", "--out", tmp_path / "d.json"])
    one_line(code, err, "A is not a rectangular array of numbers: A[0][1] has 1 entries, A[0][0] has 2 entries")


@pytest.mark.parametrize("argv, pattern", [
    (["--cbar", "[[1,2"], "--cbar: cannot read '[[1,2' as JSON (Expecting ',' delimiter at character 5)"),
    (["--cbar", "[[1,2],[3]]"], "--cbar: '[[1,2],[3]]' is not a rectangular array of numbers"),
    (["--R", "inf"], "--R must be finite, got 'inf'"),
    (["--R", "[[NaN, 0], [0, 1]]"], "--R must be finite, got '[[NaN, 0], [0, 1]]'"),
])
def test_matrix_flags_name_the_flag_and_the_value(tmp_path, capsys, argv, pattern):
    import warnings

    method = (["quadratic-cost", "--Q", "1"] if argv[0] == "--R" else
              ["delay-hinf-tracking", "--tau-bar", "0.01", "--reference", "seed003"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # no numpy RuntimeWarning before the error
        code, _, err = call(capsys, design_cli, ["two_link_9rule", *method, *argv, "--out", tmp_path / "d.json"])
    one_line(code, err, pattern)


def test_nonsense_flag_combinations_are_refused(tmp_path, capsys):
    code, _, err = call(capsys, evaluate, [LEE4, "--baseline", "zero", "--grid", "x0.0=0.1", "--log-color",
                                           "--linear-color", "--out", tmp_path / "o"])
    one_line(code, err, "argument --linear-color: not allowed with argument --log-color")
    code, _, err = call(capsys, margins_cli, [LEE4, "--baseline", "lqr", "--parameter", "delay", "--energy-bound",
                                              "-1", "--limit", "0.01", "--out", tmp_path / "m"])
    one_line(code, err, "--energy-bound must be a positive finite number (the bound B on int z'Qz dt), got -1.0")
    code, _, err = call(capsys, margins_cli, [LEE4, "--baseline", "lqr", "--parameter", "nosuch", "--limit", "1",
                                              "--out", tmp_path / "m"])
    one_line(code, err, "--parameter: unknown grid field 'nosuch'; fields: mass")
    assert list(tmp_path.iterdir()) == []


def test_identify_negative_domain_and_non_finite_mjcf_attributes(tmp_path, capsys):
    assert "--domain=-1:1" in identify_cli.build_parser().format_help().replace("\n", " ").replace("  ", "")
    code, _, err = call(capsys, identify_cli, [CARTPOLE_XML, *PEND_ID, "--domain", "-0.5:0.5,-1:1",
                                               "--out", tmp_path / "m.json"])
    one_line(code, err, "argument --domain: expected one argument (a value that starts with '-' needs the form "
                        "--flag=VALUE)")
    bad = tmp_path / "gear_nan.xml"
    bad.write_text(CARTPOLE_XML.read_text().replace('gear="1.0"', 'gear="nan"'))
    code, _, err = call(capsys, identify_cli, [bad, *PEND_ID, "--linearize", "--out", tmp_path / "m.json"])
    one_line(code, err, f"MJCF '{bad}': <motor name='force'> has a non-finite gear='nan'; give finite numbers")
    assert not (tmp_path / "m.json").exists()
