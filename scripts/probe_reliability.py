#!/usr/bin/env python
"""Run the reliability probes of issue 13 against a checkout and print one line per probe.

    python scripts/probe_reliability.py [--root DIR] [--timeout S]

Each probe runs the scripts of ``--root`` (default: this checkout) in a fresh process with
``PYTHONPATH=ROOT``, an address-space limit of 6 GB and a time limit, so an old checkout that
hangs or runs away is stopped; the line gives the exit status, the number of stderr lines, and
what was left on disk.  Use it to compare a checkout before and after a change (the table of the
issue's report); the tests are tests/scripts/test_cli_faults.py and friends.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LEE4 = "TSFuzzy/Lee4-v0"


class Probe:
    def __init__(self, root: Path, timeout: float):
        self.root, self.timeout = root, timeout
        self.env = dict(os.environ, PYTHONPATH=str(root), OPENBLAS_NUM_THREADS="1")

    def _limits(self, fsize=None):
        def f():
            resource.setrlimit(resource.RLIMIT_AS, (6 << 30, 6 << 30))
            if fsize is not None:
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
                resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
        return f

    def popen(self, script, *args, fsize=None, **kw):
        return subprocess.Popen([sys.executable, str(self.root / "scripts" / script), *map(str, args)],
                                cwd=str(self.root), env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, preexec_fn=self._limits(fsize), **kw)

    def run(self, script, *args, fsize=None, timeout=None):
        p = self.popen(script, *args, fsize=fsize, start_new_session=True)
        try:
            out, err = p.communicate(timeout=timeout or self.timeout)
            return p.returncode, out, err
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            out, err = p.communicate()
            return "hung", out, err


def nlines(err: str) -> int:
    return len([ln for ln in err.splitlines() if ln.strip()])


def last(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    return (lines[-1][:110] if lines else "")


def left(folder: Path) -> str:
    hidden = [p.name for p in folder.iterdir() if p.name.startswith(".")]
    return f", left {len(hidden)} hidden ({hidden[0][:30]}...)" if hidden else ""


def workers_of(pid: int) -> list[int]:
    me = Path(f"/proc/{pid}/cmdline").read_bytes()
    kids = []
    for t in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids += [int(c) for c in (t / "children").read_text().split()]
        except OSError:
            pass
    out = []
    for c in kids:
        try:
            if Path(f"/proc/{c}/cmdline").read_bytes() == me:
                out.append(c)
        except OSError:
            pass
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default=str(Path(__file__).resolve().parents[1]), help="checkout to probe")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds before a probe counts as hung")
    args = ap.parse_args(argv)
    P = Probe(Path(args.root).resolve(), args.timeout)
    tmp = Path(tempfile.mkdtemp(prefix="probe_"))
    rows = []

    def row(name, res):
        rows.append((name, res))
        print(f"{name:58s} | {res}", flush=True)

    # a design to work with (pendulum_2rule: plant cartpole, 2 states, 1 input)
    d = tmp / "pend.json"
    rc, _, err = P.run("design.py", "pendulum_2rule", "stabilize", "--out", d)
    assert rc == 0, err

    # 1: SIGKILL one of two workers
    out = tmp / "sw"
    p = P.popen("evaluate.py", LEE4, "--baseline", "lqr", "--grid", "x0.0=0.1,0.2,0.3,0.4", "--t-final", "10",
                "--workers", "2", "--no-progress", "--out", out, start_new_session=True)
    t0 = time.monotonic()
    while len(workers_of(p.pid)) < 2 and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    time.sleep(0.5)
    os.kill(workers_of(p.pid)[0], signal.SIGKILL)
    try:
        _, err = p.communicate(timeout=args.timeout)
        n = len((out / "results.csv").read_text().splitlines()) - 1 if (out / "results.csv").exists() else 0
        row("kill -9 a worker of a 2-worker sweep", f"exit {p.returncode}, {n}/4 rows{left(tmp)}")
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        row("kill -9 a worker of a 2-worker sweep", f"hung ({args.timeout:g} s, killed){left(tmp)}")

    # 2: special files, symlinks, modes
    if os.geteuid() == 0:
        dev = tmp / "full"
        os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 7))
        rc, out_, err = P.run("design.py", "pendulum_2rule", "stabilize", "--out", dev)
        row("design.py --out <char device 1:7, like /dev/full>",
            f"exit {rc}, {'still a device' if stat.S_ISCHR(os.lstat(dev).st_mode) else 'REPLACED by a file'}, "
            f"stdout {'says wrote' if 'wrote' in out_ else 'no wrote'}")
    fifo = tmp / "fifo"
    os.mkfifo(fifo)
    rc, _, err = P.run("design.py", "pendulum_2rule", "stabilize", "--out", fifo)
    row("design.py --out <FIFO>", f"exit {rc}, {'still a FIFO' if stat.S_ISFIFO(os.lstat(fifo).st_mode) else 'REPLACED'}")
    real, link = tmp / "real.json", tmp / "link.json"
    real.write_text("{}")
    link.symlink_to(real)
    old = os.umask(0o022)
    rc, _, err = P.run("design.py", "pendulum_2rule", "stabilize", "--out", link)
    os.umask(old)
    row("design.py --out <symlink> (umask 022)",
        f"exit {rc}, {'link kept' if link.is_symlink() else 'link replaced by a file'}, mode "
        f"{oct(stat.S_IMODE(os.stat(link).st_mode))}")

    # 3: OS and memory errors
    f = tmp / "afile"
    f.write_text("x")
    rc, _, err = P.run("rollout.py", LEE4, "--baseline", "zero", "--t-final", "0.1", "--out", f)
    row("rollout.py --out <existing file>", f"exit {rc}, {nlines(err)} stderr line(s): {last(err)}")
    dd = tmp / "adir"
    dd.mkdir()
    rc, _, err = P.run("rollout.py", LEE4, "--design", dd, "--out", tmp / "o1")
    row("rollout.py --design <directory>", f"exit {rc}, {nlines(err)} stderr line(s): {last(err)}")
    fs = tmp / "fsize"
    fs.mkdir()
    rc, _, err = P.run("rollout.py", LEE4, "--baseline", "lqr", "--t-final", "2", "--out", fs / "run", fsize=20000)
    row("rollout.py with a 20 kB file-size limit (EFBIG: 'disk full')",
        f"exit {rc}, {nlines(err)} stderr line(s): {last(err)}{left(fs)}")
    t0 = time.monotonic()
    rc, _, err = P.run("rollout.py", LEE4, "--baseline", "zero", "--t-final", "1e9", "--out", tmp / "o2")
    row("rollout.py --t-final 1e9 (6 GB address space)",
        f"exit {rc} after {time.monotonic() - t0:.1f} s, {nlines(err)} line(s): {last(err)[:80]}")

    # 4: signals
    for sig in (signal.SIGINT, signal.SIGTERM):
        sub = tmp / f"sig{int(sig)}"
        sub.mkdir()
        p = P.popen("rollout.py", LEE4, "--baseline", "lqr", "--t-final", "500", "--out", sub / "run")
        t0 = time.monotonic()
        while not any(sub.iterdir()) and time.monotonic() - t0 < 30:
            time.sleep(0.05)
        time.sleep(0.3)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
        row(f"rollout.py, {signal.Signals(sig).name} during the episode",
            f"exit {p.returncode}, {nlines(err)} stderr line(s){left(sub)}")

    # 5: reruns
    run = tmp / "rerun"
    P.run("rollout.py", LEE4, "--baseline", "zero", "--t-final", "0.2", "--out", run)
    P.run("rollout.py", LEE4, "--baseline", "zero", "--t-final", "0.2", "--no-plot", "--out", run)
    row("rollout.py rerun with --no-plot into the same --out",
        "stale trajectory.png kept" if (run / "trajectory.png").exists() else "trajectory.png gone (one run)")
    sw = tmp / "rerun_sw"
    for b in ("zero", "lqr"):
        P.run("evaluate.py", LEE4, "--baseline", b, "--grid", "x0.0=0.1,0.2", "--t-final", "0.2", "--workers", "1",
              "--no-progress", "--out", sw)
    row("evaluate.py rerun with another design label", f"files: {sorted(p.name for p in sw.iterdir())}")

    # 9: stripped design on the buck converter
    doc = json.loads(d.read_text())
    doc["model_fingerprint"] = None
    doc["model"]["meta"].pop("plant", None)
    s = tmp / "stripped.json"
    s.write_text(json.dumps(doc))
    rc, _, err = P.run("rollout.py", "TSFuzzy/Buck-v0", "--design", s, "--t-final", "0.1", "--no-plot",
                       "--out", tmp / "o3")
    row("stripped pendulum design on Buck", f"exit {rc}: {last(err)[:90]}")
    rc, _, err = P.run("rollout.py", "TSFuzzy/Buck-v0", "--design", s, "--trust-design", "--t-final", "0.1",
                       "--no-plot", "--out", tmp / "o4")
    row("  ... with --trust-design", f"exit {rc}: {last(err)[:90]}")

    # 11: values
    for extra in (["--workers", "0"], ["--workers", "-3"], ["--converge-tol", "-1"], ["--transient", "100"],
                  ["--transient", "nan"]):
        rc, _, err = P.run("evaluate.py", LEE4, "--baseline", "zero", "--grid", "x0.0=0.1,0.2", "--t-final", "0.2",
                           "--no-progress", *extra, "--out", tmp / "o5")
        row(f"evaluate.py {' '.join(extra)}", f"exit {rc}: {last(err)[:90]}")
        if (tmp / "o5").exists():
            import shutil

            shutil.rmtree(tmp / "o5")
    t0 = time.monotonic()
    rc, _, err = P.run("evaluate.py", LEE4, "--baseline", "zero", "--grid", "x0.0=0:1:1000", "--grid", "x0.1=0:1:1000",
                       "--t-final", "0.01", "--no-progress", "--out", tmp / "o6", timeout=20)
    row("evaluate.py with a 10^6-point grid", f"{rc if rc == 'hung' else 'exit ' + str(rc)} after "
        f"{time.monotonic() - t0:.1f} s: {last(err)[:80]}")

    # 14: argparse
    rc, _, err = P.run("evaluate.py", LEE4, "--workers", "two", "--out", tmp / "o7")
    row("evaluate.py --workers two (argparse)", f"exit {rc}, {nlines(err)} stderr line(s)")
    print(f"(files under {tmp})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
