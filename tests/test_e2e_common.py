"""Shared, cached pieces of the end-to-end tests (designs are solved once per test session).

No tests here: the other ``test_e2e_*`` modules import these helpers.
"""
from __future__ import annotations

import functools
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "scripts"
if str(SCRIPTS) not in sys.path:
    sys.path.insert(0, str(SCRIPTS))
os.environ.setdefault("MUJOCO_GL", "osmesa")

import testbed  # noqa: E402

PI = math.pi
AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], dtype=float)
AR_359 = np.array([[0.0, 1.0], [-4.0, -3.0]])

#: seed 003 eq. (23): the one-rule "robust" gain of Sun et al. 2007, u = K x
SEED003_K23 = np.array([[-115.6439, -49.9782, -13.4219, -3.7453],
                        [14.6547, -3.4203, -62.7788, -22.1846]])


def seed003_cbar() -> np.ndarray:
    C = np.zeros((2, 8))
    C[0, 0], C[0, 4], C[1, 2], C[1, 6] = 10, -10, 10, -10
    return C


@functools.lru_cache(maxsize=None)
def gc_design():
    """Thesis Sec. 3.5.1, Theorem 3.2 (Tanaka-Wang relaxation: ~2 s; same J0 as Lemma A.1 to 6 digits)."""
    return testbed.design_manipulator_gc(relaxation="tanaka_wang")


@functools.lru_cache(maxsize=None)
def delay_design():
    """Seed 003 eq. (17)-(22), tau_bar = 30 ms, d2 = d3 = d4 = 0.1, one common gain (~25 s)."""
    from controllers.lmi import delay_hinf_tracking
    from models.library import get_model

    return delay_hinf_tracking(get_model("two_link_9rule"), AR_354, seed003_cbar(), 0.030, 0.1, 0.1, 0.1,
                               gains="common")


@functools.lru_cache(maxsize=None)
def cartpole_design():
    """Thesis Sec. 3.5.2, Theorem 3.4, Table 3.1 weights Q = 1e5 I, R = 1, eq. (3.59), x(0) = [pi/3, 0]."""
    from controllers.lmi import guaranteed_cost_tracking, reference_energy
    from models.library import get_model

    E = reference_energy(lambda t: np.array([0.0, 5.0 * np.sin(t)]), 20.0)
    return guaranteed_cost_tracking(get_model("cartpole_5rule"), 1e5 * np.eye(2), 1.0, AR_359, [PI / 3, 0.0],
                                    [0.0, 0.0], E)


def saved(design, tmp_path: Path, name: str) -> Path:
    p = tmp_path / name
    design.save(p)
    return p


def run_cli(script: str, *args, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, MUJOCO_GL="osmesa")
    return subprocess.run([sys.executable, str(SCRIPTS / script), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=str(ROOT))


def episode(cfg, source, **kw):
    """(traj, metrics) of one episode without files."""
    res = testbed.rollout(cfg, source, **kw)
    return res["traj"], res["metrics"]
