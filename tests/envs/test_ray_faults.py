"""Ray's own faults (issue 21, item 4) -- one line, exit status 2 (a RayFailure, a
ValueError), nothing written, no process or session folder left: an ``--address`` where nothing
listens (at once), a cluster that never answers (the connect timeout), a driver whose node died
(Ray's core ends it with exit(1): simulated, and for real by killing a local Ray's
``ray::DashboardAgent`` mid-sweep, ``slow``, about 20 s).  Every test here needs this process to
run no Ray of its own (the backend then drives Ray from a forked child; tests/envs/
test_ray_backend.py runs one in-process, for its module only)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tsfuzzy.controllers.evaluation import load_source
from tsfuzzy.envs.config import EpisodeConfig
from tsfuzzy.envs.sweep import sweep

from ._procs import cmdline, descendants

ROOT = Path(__file__).resolve().parents[2]
LEE4 = "TSFuzzy/Lee4-v0"


@pytest.fixture(autouse=True)
def no_ray_in_this_process():
    ray = pytest.importorskip("ray", reason="the Ray extra is not installed: pip install -e '.[cluster]'")
    if ray.is_initialized():
        pytest.skip("a Ray of this test process is running: the backend would drive it in here")
    yield


def _listening_socket():
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(8)
    return s


def test_an_address_where_nothing_listens_is_one_error_at_once(tmp_path):
    import socket
    import time

    with socket.socket() as s:          # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cfg = EpisodeConfig("TSFuzzy/Lee4-v0", t_final=0.1)
    t0 = time.monotonic()
    with pytest.raises(ValueError, match=rf"no Ray cluster at --address 127.0.0.1:{port}: Connection refused"):
        sweep(cfg, [load_source("zero")], ["x0.0=0.1"], out_dir=tmp_path / "o", backend="ray",
              address=f"127.0.0.1:{port}", progress=False)
    assert time.monotonic() - t0 < 10 and list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match=r"--address 'localhost': use HOST:PORT"):
        sweep(cfg, [load_source("zero")], ["x0.0=0.1"], out_dir=tmp_path / "o", backend="ray", address="localhost",
              progress=False)


def test_a_cluster_that_never_answers_times_out_with_one_error(tmp_path):
    """Something listens at the address but is no Ray (Ray itself retries for minutes): the
    driver child is stopped after connect_timeout, one error, nothing written, no temp folder."""
    import time

    from tsfuzzy.envs import ray_backend as rb
    from tsfuzzy.envs.sweep import _Task

    made = []
    real_root = rb._temp_root
    with _listening_socket() as s:
        port = s.getsockname()[1]
        t0 = time.monotonic()
        rb_root = lambda: made.append(real_root()) or made[-1]   # noqa: E731
        try:
            rb._temp_root = rb_root
            with pytest.raises(rb.RayFailure, match=rf"the Ray cluster at 127.0.0.1:{port} did not answer within 3 s"):
                rb.run_tasks_ray([_Task(0, 0, (), 0)], 1, (), progress=False, address=f"127.0.0.1:{port}",
                                 connect_timeout=3)
        finally:
            rb._temp_root = real_root
    assert time.monotonic() - t0 < 20
    assert made and not any(os.path.exists(p) for p in made)


def test_a_driver_that_dies_is_one_error_and_the_sweep_writes_nothing(tmp_path, monkeypatch):
    """What Ray's core does when the driver's node dies (a killed raylet or DashboardAgent):
    exit(1) with its log lines on stderr.  Simulated here in the forked driver (the real fault:
    tests/envs/test_ray_cluster.py); the sweep's process reports it in one line, its staging
    folder is removed."""
    from tsfuzzy.envs import ray_backend as rb

    parent = os.getpid()

    def dies(ray, *a, **k):
        assert os.getpid() != parent, "the driver must run in a child process"
        os.write(2, b"[2026-01-01 00:00:00,000 E 1 2] core_worker.cc:609: :info_message: lost objects\n"
                    b"\x1b[33m(raylet)\x1b[0m The node with node id: abc and address: 10.0.0.1 has been marked "
                    b"dead because the detector has missed too many heartbeats from it. This can happen ...\n")
        os._exit(1)           # as Ray's C++ core does: its lines on fd 2, no Python clean-up

    monkeypatch.setattr(rb, "_drive", dies)
    cfg = EpisodeConfig("TSFuzzy/Lee4-v0", t_final=0.1)
    with pytest.raises(rb.RayFailure, match=r"^the Ray driver of a local Ray died \(exit status 1\) during the sweep: "
                                            r"The node with node id: abc and address: 10.0.0.1 has been marked dead "
                                            r"because the detector has missed too many heartbeats from it.; nothing "
                                            r"written$"):
        sweep(cfg, [load_source("zero")], ["x0.0=0.1"], out_dir=tmp_path / "o", backend="ray", progress=False)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_killed_ray_system_process_is_one_line_and_leaves_nothing(tmp_path):
    """A local Ray's ``ray::DashboardAgent`` killed mid-sweep: Ray ends its driver (exit 1 from
    C++, raw log lines); the sweep reports one line, exit status 2, no staging folder, and the
    local Ray's session folder (in a temporary folder, not /tmp/ray) and processes are gone."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, str(ROOT / "scripts" / "evaluate.py"), LEE4, "--baseline", "lqr",
                          "--grid", "x0.0=0.1:0.4:8", "--t-final", "40", "--workers", "2", "--backend", "ray",
                          "--no-progress", "--out", str(tmp_path / "sw")], cwd=str(ROOT), env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        t0 = time.monotonic()
        agent, session = None, None
        while agent is None and time.monotonic() - t0 < 120:
            kids = descendants(p.pid)
            agent = next((k for k in kids if cmdline(k).startswith("ray::DashboardAgent")), None)
            raylet = next((cmdline(k) for k in kids if "/raylet " in cmdline(k)), "")
            if "--session_dir=" in raylet:
                session = raylet.split("--session_dir=", 1)[1].split()[0]
            assert p.poll() is None, p.communicate()
            time.sleep(0.1)
        assert agent is not None and session is not None
        assert "/tsfuzzy-ray-" in session and not session.startswith("/tmp/ray/")   # not in /tmp/ray
        time.sleep(2.0)                          # episodes are running
        os.kill(agent, signal.SIGKILL)
        _, stderr = p.communicate(timeout=180)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1, stderr
    # the agent killed while the episodes run ends the driver; on a loaded machine the kill can land
    # while the local Ray is still starting, which Ray reports as a failed start: one line either way
    assert (lines[0].startswith("error: the Ray driver of a local Ray died (exit status 1) during the sweep")
            or lines[0].startswith("error: a local Ray failed: ")), lines[0]
    assert lines[0].endswith("; nothing written")
    assert list(tmp_path.iterdir()) == []
    root = str(Path(session).parent)
    assert not os.path.exists(root)
    t0 = time.monotonic()                        # the local Ray's processes end (workers follow their raylet)
    while time.monotonic() - t0 < 60:
        left = [pid for pid in map(int, filter(str.isdigit, os.listdir("/proc"))) if root in cmdline(pid)]
        if not left:
            break
        time.sleep(0.5)
    assert not left, [cmdline(q) for q in left]
