"""What a cluster user meets (issue 21, item 4): two Ray nodes on this machine -- ``ray start
--head`` and a second ``ray start --address=...`` on loopback --, a sweep across both through
``scripts/evaluate.py --backend ray --address``, and the second node killed (SIGKILL, its raylet
and workers) while it runs episodes.  Ray re-runs the lost tasks on the head (one retry), the
sweep ends normally and results.csv is byte-identical to the local backend's.

Marked ``ray_cluster`` (pyproject.toml): it takes about 80 s here (two Ray starts and a
node-death detection on a shared 2-core machine), more than the ~60 s a default test run
allows, so the default run (addopts) leaves it out; ``pytest -m ray_cluster`` runs it.  The
nodes keep their session in a temporary folder and are stopped, with every process they
started, whatever the outcome.

Ray's faults on one machine (an address where nothing listens, a cluster that never answers, a
driver whose node dies, a killed Ray system process): tests/envs/test_ray_faults.py.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from ._procs import cmdline, descendants

ROOT = Path(__file__).resolve().parents[2]
LEE4 = "TSFuzzy/Lee4-v0"
GRID = "x0.0=0.1:0.6:6"          # 6 episodes of 40 s (about 4 s of work each here)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _kill_tree(proc: subprocess.Popen) -> None:
    """SIGKILL a node: the `ray start --block` process, its group and every process below it
    (Ray's workers run in their own process groups)."""
    pids = descendants(proc.pid)
    for sig_target in [proc.pid] + pids:
        try:
            os.kill(sig_target, signal.SIGKILL)
        except ProcessLookupError:
            pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


def _wait_log(path: Path, text: str, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if path.exists() and text in path.read_text(errors="replace"):
            return
        if proc.poll() is not None:
            raise AssertionError(f"ray start exited ({proc.returncode}): {path.read_text(errors='replace')[-2000:]}")
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {text!r} in {path}")


def _ray_start(args: list[str], log: Path, env: dict) -> subprocess.Popen:
    fh = open(log, "w")
    try:
        return subprocess.Popen([sys.executable, "-m", "ray.scripts.scripts", "start", "--block",
                                 "--disable-usage-stats", *args], stdout=fh, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True, cwd=str(ROOT))
    finally:
        fh.close()


@pytest.mark.ray_cluster
@pytest.mark.slow
def test_a_sweep_across_two_nodes_survives_losing_one(tmp_path):
    pytest.importorskip("ray", reason="the Ray extra is not installed: pip install -e '.[cluster]'")
    t_start = time.monotonic()
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="tsfz-rc-", dir="/tmp")      # short: Ray's socket paths
    env = dict(os.environ, PYTHONPATH=str(ROOT), RAY_USAGE_STATS_ENABLED="0", OMP_NUM_THREADS="1")
    nodes = []
    try:
        head = _ray_start(["--head", f"--port={port}", "--num-cpus=1", "--include-dashboard=false",
                           f"--temp-dir={temp}"], tmp_path / "head.log", env)
        nodes.append(head)
        _wait_log(tmp_path / "head.log", "Ray runtime started", head)
        second = _ray_start([f"--address=127.0.0.1:{port}", "--num-cpus=2"], tmp_path / "second.log", env)
        nodes.append(second)
        _wait_log(tmp_path / "second.log", "Ray runtime started", second)
        t_nodes = time.monotonic() - t_start

        out = tmp_path / "ray"
        sweep = subprocess.Popen([sys.executable, str(ROOT / "scripts" / "evaluate.py"), LEE4, "--baseline", "lqr",
                                  "--grid", GRID, "--t-final", "40", "--backend", "ray", "--address",
                                  f"127.0.0.1:{port}", "--workers", "3", "--no-progress", "--out", str(out)],
                                 cwd=str(ROOT), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            # the second node runs an episode: a worker below its raylet executes _ray_task
            t0 = time.monotonic()
            busy = []
            while not busy and time.monotonic() - t0 < 120:
                busy = [p for p in descendants(second.pid) if "_ray_task" in cmdline(p)]
                assert sweep.poll() is None, sweep.communicate()
                time.sleep(0.1)
            assert busy, "no episode ever ran on the second node"
            time.sleep(0.5)
            _kill_tree(second)
            stdout, stderr = sweep.communicate(timeout=300)
        finally:
            if sweep.poll() is None:
                sweep.kill()
                sweep.communicate()
        assert sweep.returncode == 0, stderr
        assert "6 episodes in" in stdout

        local = tmp_path / "local"
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "evaluate.py"), LEE4, "--baseline", "lqr",
                            "--grid", GRID, "--t-final", "40", "--workers", "1", "--no-progress", "--out",
                            str(local)], cwd=str(ROOT), env=env, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        a, b = (out / "results.csv").read_bytes(), (local / "results.csv").read_bytes()
        assert a == b and len(a.decode().splitlines()) == 7 and "failed" not in a.decode().splitlines()[0]
        print(f"nodes up in {t_nodes:.1f} s, whole test {time.monotonic() - t_start:.1f} s")
    finally:
        for node in nodes:
            if node.poll() is None:
                _kill_tree(node)
        import shutil

        shutil.rmtree(temp, ignore_errors=True)

