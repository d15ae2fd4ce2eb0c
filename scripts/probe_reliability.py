#!/usr/bin/env python
"""Run the reliability probes of issues 13 and 21 against a checkout and print one line per probe.

    python scripts/probe_reliability.py [--root DIR] [--timeout S] [--round 13|21|all] [--no-ray]

Each probe runs the scripts of ``--root`` (default: this checkout) in a fresh process with
``PYTHONPATH=ROOT``, an address-space limit of 6 GB (not for the Ray probes: Ray reserves more
address space than that) and a time limit, so an old checkout that hangs or runs away is
stopped; the line gives the exit status, the number of stderr lines, and what was left on disk.
Use it to compare a checkout before and after a change (the table of the issue's report); the
tests are tests/scripts/test_cli_faults.py, tests/envs/test_env_reliability.py,
tests/envs/test_ray_backend.py, tests/envs/test_ray_cluster.py and friends.  Round 21 (issue 21)
adds: sizes checked up front (identification grid, vector env, --workers), Ray faults (an
address where nothing listens, a killed ``ray::DashboardAgent``, session folders), reproduce.py's
output rules, per-row vector resets, --trust-design, nested JSON, duplicate rules, flattened
shapes, step before reset, and messages that must name the value.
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

    def _limits(self, fsize=None, aslimit=True):
        def f():
            if aslimit:
                resource.setrlimit(resource.RLIMIT_AS, (6 << 30, 6 << 30))
            if fsize is not None:
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
                resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
        return f

    def popen(self, script, *args, fsize=None, aslimit=True, **kw):
        cmd = [sys.executable, "-c", args[0]] if script == "-c" else \
            [sys.executable, str(self.root / "scripts" / script), *map(str, args)]
        return subprocess.Popen(cmd, cwd=str(self.root), env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, preexec_fn=self._limits(fsize, aslimit), **kw)

    def run(self, script, *args, fsize=None, timeout=None, aslimit=True):
        p = self.popen(script, *args, fsize=fsize, aslimit=aslimit, start_new_session=True)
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
    ap.add_argument("--round", choices=("13", "21", "all"), default="all", help="which issue's probes (default all)")
    ap.add_argument("--no-ray", action="store_true", help="skip the Ray probes (about two minutes)")
    args = ap.parse_args(argv)
    P = Probe(Path(args.root).resolve(), args.timeout)
    tmp = Path(tempfile.mkdtemp(prefix="probe_"))
    rows = []

    def row(name, res):
        rows.append((name, res))
        print(f"{name:58s} | {res}", flush=True)

    if args.round in ("21", "all"):
        round21(P, tmp, row, ray=not args.no_ray)
    if args.round == "21":
        print(f"(files under {tmp})")
        return 0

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
    kept = "still a FIFO" if stat.S_ISFIFO(os.lstat(fifo).st_mode) else "REPLACED"
    row("design.py --out <FIFO>", f"exit {rc}, {kept}")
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


def _line(rc, err) -> str:
    return f"{rc if rc == 'hung' else 'exit ' + str(rc)}, {nlines(err)} stderr line(s): {last(err)[:100]}"


def _peak_workers(p) -> int:
    peak = 0
    while p.poll() is None:
        peak = max(peak, len(workers_of(p.pid)))
        time.sleep(0.05)
    return peak


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        q = todo.pop()
        for t in Path(f"/proc/{q}/task").glob("*"):
            try:
                kids = [int(c) for c in (t / "children").read_text().split()]
            except OSError:
                continue
            out += kids
            todo += kids
    return out


def _cmd(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _ray_sessions() -> set:
    return {p.name for p in Path("/tmp/ray").glob("session_2*")} if Path("/tmp/ray").is_dir() else set()


def round21(P: Probe, tmp: Path, row, ray: bool = True) -> None:
    """The probes of issue 21 (module docstring)."""
    cart = P.root / "models" / "mjcf" / "cartpole.xml"
    pend = ["--state", "q:hinge,v:hinge", "--inputs", "force"]
    # 1: sizes
    t0 = time.monotonic()
    rc, _, err = P.run("identify.py", cart, *pend, "--domain=-0.5:0.5,-1:1", "--premise", "q:hinge:3", "--sampler",
                       "grid", "--grid", "3000,3000,300", "--out", tmp / "id.json")
    row("21.1 identify.py --sampler grid --grid 3000,3000,300", f"{_line(rc, err)} ({time.monotonic() - t0:.1f} s)")
    t0 = time.monotonic()
    rc, _, err = P.run("-c", "import gymnasium as gym, tsfuzzy.envs; gym.make_vec('TSFuzzy/CartPole-v0', "
                             "num_envs=10**6, vectorization_mode='vector_entry_point')")
    row("21.1 make_vec(CartPole, num_envs=10**6)", f"{_line(rc, err)} ({time.monotonic() - t0:.1f} s)")
    p = P.popen("evaluate.py", LEE4, "--baseline", "lqr", "--grid", "x0.0=0:0.4:41", "--t-final", "2", "--workers",
                "1000", "--no-progress", "--out", tmp / "w1000", start_new_session=True)
    peak = _peak_workers(p)
    out, err = p.communicate()
    note = next((ln for ln in out.splitlines() if ln.startswith("note:")), "no note")
    row("21.1 evaluate.py --workers 1000 (41 episodes)", f"exit {p.returncode}, peak {peak} worker processes; {note}")

    # 4: Ray
    if ray:
        t0 = time.monotonic()
        rc, _, err = P.run("evaluate.py", LEE4, "--baseline", "lqr", "--grid", "x0.0=0.1", "--t-final", "0.2",
                           "--backend", "ray", "--address", "127.0.0.1:1", "--no-progress", "--out", tmp / "ray1",
                           aslimit=False)
        row("21.4 --backend ray --address 127.0.0.1:1", f"{_line(rc, err)} ({time.monotonic() - t0:.1f} s)")
        before = _ray_sessions()
        sub = tmp / "rayk"
        sub.mkdir()
        p = P.popen("evaluate.py", LEE4, "--baseline", "lqr", "--grid", "x0.0=0.1:0.4:8", "--t-final", "40",
                    "--workers", "2", "--backend", "ray", "--no-progress", "--out", sub / "sw", aslimit=False,
                    start_new_session=True)
        t0, agent = time.monotonic(), None
        while agent is None and time.monotonic() - t0 < 120 and p.poll() is None:
            agent = next((k for k in _descendants(p.pid) if _cmd(k).startswith("ray::DashboardAgent")), None)
            time.sleep(0.1)
        if agent is not None:
            time.sleep(3.0)
            os.kill(agent, signal.SIGKILL)
        try:
            _, err = p.communicate(timeout=180)
            res = _line(p.returncode, err)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            _, err = p.communicate()
            res = "hung (180 s, killed)"
        new = sorted(_ray_sessions() - before)
        row("21.4 ray::DashboardAgent killed mid-sweep", f"{res}{left(sub)}; new /tmp/ray session folders: {len(new)}")

    # 5: reproduce.py
    rep = tmp / "rep"
    P.run("reproduce.py", "--only", "003-fig2", "--out", rep)
    P.run("reproduce.py", "--only", "ch2-t2.1-a21", "--out", rep)
    row("21.5 reproduce.py rerun with another --only", f"folder holds {sorted(q.name for q in rep.iterdir())}")
    for sig in (signal.SIGINT, signal.SIGTERM):
        sub = tmp / f"repsig{int(sig)}"
        sub.mkdir()
        p = P.popen("reproduce.py", "--only", "003-fig2", "--out", sub / "rep")
        t0 = time.monotonic()
        while not any(sub.iterdir()) and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        time.sleep(1.0)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
        row(f"21.5 reproduce.py, {signal.Signals(sig).name}",
            f"exit {p.returncode}, {nlines(err)} stderr line(s), left {sorted(q.name for q in sub.iterdir())}")
    rc, _, err = P.run("reproduce.py", "--only", "nosuch", "--out", tmp / "rep2")
    row("21.5 reproduce.py --only nosuch", f"exit {rc}, {nlines(err)} stderr line(s)")

    # 6, 10, 11, 12: the envs
    env_code = {
        "21.6 vector reset [{delay: 0.03}, {noise: -1}], then a step":
            "import numpy as np, gymnasium as gym, tsfuzzy.envs\n"
            "v = gym.make_vec('TSFuzzy/CartPole-v0', num_envs=2, vectorization_mode='vector_entry_point')\n"
            "v.reset(seed=0)\n"
            "try:\n    v.reset(options=[{'delay': 0.03}, {'noise': -1}])\nexcept ValueError:\n    pass\n"
            "print('delays', [e.tau for e in v.envs])",
        "21.10 reset(options={x0: [[0.1, 0], [0.2, 0]]})":
            "import tsfuzzy.envs as E\ne = E.make_env('TSFuzzy/CartPole-v0').unwrapped\n"
            "print('x', e.reset(options={'x0': [[0.1, 0], [0.2, 0]]})[1]['x'].round(2).tolist())",
        "21.11 step() before reset() (unwrapped)":
            "import numpy as np, tsfuzzy.envs as E\nE.make_env('TSFuzzy/CartPole-v0').unwrapped.step(np.zeros(1))",
        "21.11 vector step() before reset()":
            "import numpy as np, gymnasium as gym, tsfuzzy.envs\n"
            "gym.make_vec('TSFuzzy/CartPole-v0', num_envs=2, vectorization_mode='vector_entry_point')"
            ".step(np.zeros((2, 1)))",
        "21.12 reset(options=[1, 2])":
            "import tsfuzzy.envs as E\nE.make_env('TSFuzzy/CartPole-v0').unwrapped.reset(options=[1, 2])",
        "21.9 RuleBase with a duplicate rule":
            "from tsfuzzy.models.library import get_model\nfrom tsfuzzy.models.fuzzy import RuleBase\n"
            "rb = get_model('pendulum_2rule').rule_base\n"
            "print('rules', RuleBase(rb.premises, tuple(rb.rules) + (rb.rules[0],)).n_rules)",
        "21.12 StagingDir ResourceWarning (python -W always)":
            "import warnings, gc, tempfile, pathlib\nwarnings.simplefilter('always')\n"
            "from tsfuzzy.models.io import StagingDir\nd = pathlib.Path(tempfile.mkdtemp()) / 'o'\nd.mkdir()\n"
            "(d / 'metrics.json').write_text('{}')\n"
            "st = StagingDir(d)\nst.write_json('metrics.json', {})\nst.commit()\ngc.collect()\nprint('done')",
    }
    for name, code in env_code.items():
        rc, out, err = P.run("-c", code)
        ws = sum("ResourceWarning" in ln for ln in err.splitlines())
        row(name, f"exit {rc}: {(last(err) if rc else out.strip())[:90]}" + (f" ({ws} ResourceWarning)" if ws else ""))

    # 7: --trust-design
    d = tmp / "pend.json"
    P.run("design.py", "pendulum_2rule", "stabilize", "--out", d)
    doc = json.loads(d.read_text())
    doc["gains"]["K"] = [[[v * 1e6 for v in r] for r in K] for K in doc["gains"]["K"]]
    tampered = tmp / "tampered.json"
    tampered.write_text(json.dumps(doc))
    t0 = time.monotonic()
    rc, _, err = P.run("rollout.py", "TSFuzzy/CartPole-v0", "--design", tampered, "--trust-design", "--t-final", "0.5",
                       "--no-plot", "--out", tmp / "t1")
    row("21.7 tampered design (K x 1e6) with --trust-design", f"{_line(rc, err)[:80]} ({time.monotonic() - t0:.1f} s)")
    rc, _, err = P.run("rollout.py", "TSFuzzy/CartPole-v0", "--design", tampered, "--trust-design", "--t-final", "0.5",
                       "--physics-dt", "0.001", "--allow-coarse-step", "--no-plot", "--out", tmp / "t2")
    m = json.loads((tmp / "t2" / "metrics.json").read_text()) if (tmp / "t2" / "metrics.json").exists() else {}
    row("  ... at --physics-dt 0.001: policy.verified, cert. applies",
        f"exit {rc}: {m.get('policy', {}).get('verified')}, {m.get('certificate', {}).get('applies')}")

    # 8, 11, 12: files and flags
    deep = tmp / "deep.json"
    deep.write_text("[" * 100000 + "]" * 100000)
    rc, _, err = P.run("rollout.py", LEE4, "--design", deep, "--out", tmp / "o8")
    row("21.8 rollout.py --design <'[' * 100000>", _line(rc, err))
    rc, _, err = P.run("design.py", deep, "stabilize", "--out", tmp / "o8.json")
    row("21.8 design.py <'[' * 100000 as the model>", _line(rc, err))
    mdoc = json.loads(json.dumps(doc["model"]))
    mdoc["A"][0][1] = [1.0]
    ragged = tmp / "ragged.json"
    ragged.write_text(json.dumps(mdoc))
    flag_runs = {
        "21.11 evaluate.py --log-color --linear-color":
            ("evaluate.py", LEE4, "--baseline", "zero", "--grid", "x0.0=0.1,0.2", "--t-final", "0.1", "--no-progress",
             "--log-color", "--linear-color", "--out", tmp / "o11"),
        "21.11 margins.py --parameter delay --energy-bound -1":
            ("margins.py", LEE4, "--baseline", "lqr", "--parameter", "delay", "--energy-bound", "-1", "--limit",
             "0.01", "--t-final", "0.2", "--out", tmp / "o12"),
        "21.12 design.py <model file with a ragged A>": ("design.py", ragged, "stabilize", "--out", tmp / "o13.json"),
        "21.12 design.py --cbar '[[1,2'":
            ("design.py", "two_link_9rule", "delay-hinf-tracking", "--tau-bar", "0.01", "--reference", "seed003",
             "--cbar", "[[1,2", "--out", tmp / "o14.json"),
        "21.12 design.py --R inf":
            ("design.py", "two_link_9rule", "quadratic-cost", "--Q", "1", "--R", "inf", "--out", tmp / "o15.json"),
        "21.12 margins.py --parameter nosuch":
            ("margins.py", LEE4, "--baseline", "lqr", "--parameter", "nosuch", "--limit", "1", "--t-final", "0.2",
             "--out", tmp / "o16"),
        "21.12 identify.py --domain -0.5:0.5,-1:1":
            ("identify.py", cart, *pend, "--domain", "-0.5:0.5,-1:1", "--out", tmp / "o17.json"),
    }
    gear = tmp / "gear_nan.xml"
    gear.write_text(cart.read_text().replace('gear="1.0"', 'gear="nan"'))
    flag_runs["21.12 identify.py <MJCF with gear=\"nan\"> --linearize"] = \
        ("identify.py", gear, *pend, "--linearize", "--out", tmp / "o18.json")
    for name, (script, *a) in flag_runs.items():
        rc, _, err = P.run(script, *a)
        row(name, _line(rc, err))


if __name__ == "__main__":
    sys.exit(main())
