"""Shared fixtures of the test suite: designs solved once per session, the CLI runner, markers.

Markers (declared in pyproject.toml): ``slow`` (over ~10 s), ``seeds`` (reproductions of a seed
document's published numbers, tests/seeds/).  Run ``pytest -m "not slow"`` for the quick subset.
"""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tsfuzzy import envs  # noqa: F401  (first: envs/__init__.py defaults MUJOCO_GL before mujoco is imported)

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "scripts"

AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], dtype=float)
AR_359 = np.array([[0.0, 1.0], [-4.0, -3.0]])


def seed003_cbar() -> np.ndarray:
    C = np.zeros((2, 8))
    C[0, 0], C[0, 4], C[1, 2], C[1, 6] = 10, -10, 10, -10
    return C


def pytest_collection_modifyitems(config, items):
    """Everything under tests/seeds/ carries the ``seeds`` marker; the files with a ``slow`` test
    run first (a stable sort by file: each file's tests stay together and in order), so that the
    parallel run (``-n auto --dist loadfile``, pyproject.toml) does not end on one long file."""
    seeds = ROOT / "tests" / "seeds"
    slow_files = set()
    for item in items:
        if seeds in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.seeds)
        if item.get_closest_marker("slow") is not None:
            slow_files.add(str(item.fspath))
    items.sort(key=lambda item: str(item.fspath) not in slow_files)


@pytest.fixture(scope="session")
def gc_design():
    """Thesis Sec. 3.5.1, Theorem 3.2 (Tanaka-Wang relaxation: ~2 s; same J0 as Lemma A.1 to 6 digits)."""
    from tsfuzzy.controllers.examples import design_manipulator_gc
    from tsfuzzy.controllers.lmi.core import solve_options

    # The end-to-end numbers of tests/seeds/test_e2e_thesis.py (late tracking error, J) were measured
    # on the point cvxpy + Clarabel returns from this bound's flat optimal set; the default CVXOPT
    # route (centred) certifies the same J0 to 4e-5 with other gains (late error 5.2 mrad vs the 5 mrad
    # bound of the test); the exact CVXOPT minimum leaves the domain by 1-3 mrad.
    with solve_options(solver="CVXPY_CLARABEL", center=None):
        return design_manipulator_gc(relaxation="tanaka_wang")


@pytest.fixture(scope="session")
def delay_design():
    """Seed 003 eq. (17)-(22), tau_bar = 30 ms, d2 = d3 = d4 = 0.1, one common gain (~25 s)."""
    from tsfuzzy.controllers.lmi import delay_hinf_tracking
    from tsfuzzy.models.library import get_model

    return delay_hinf_tracking(get_model("two_link_9rule"), AR_354, seed003_cbar(), 0.030, 0.1, 0.1, 0.1,
                               gains="common")


@pytest.fixture(scope="session")
def cartpole_design():
    """Thesis Sec. 3.5.2, Theorem 3.4, Table 3.1 weights Q = 1e5 I, R = 1, eq. (3.59), x(0) = [pi/3, 0]."""
    from tsfuzzy.controllers.lmi import guaranteed_cost_tracking, reference_energy
    from tsfuzzy.models.library import get_model

    E = reference_energy(lambda t: np.array([0.0, 5.0 * np.sin(t)]), 20.0)
    return guaranteed_cost_tracking(get_model("cartpole_5rule"), 1e5 * np.eye(2), 1.0, AR_359, [math.pi / 3, 0.0],
                                    [0.0, 0.0], E)


@pytest.fixture
def saved(tmp_path):
    """saved(design, name) -> path of the design written to tmp_path/name."""
    def _saved(design, name: str) -> Path:
        p = tmp_path / name
        design.save(p)
        return p
    return _saved


def _run_cli(script: str, *args, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPTS / script), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=str(ROOT))


@pytest.fixture
def run_cli():
    """run_cli("rollout.py", *args) -> CompletedProcess of the script in a fresh interpreter."""
    return _run_cli


@pytest.fixture
def episode():
    """episode(cfg, source, **kw) -> (traj, metrics) of one episode without files; ``source``:
    anything :func:`controllers.evaluation.load_source` takes."""
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.envs.testbed import rollout

    def _episode(cfg, source, **kw):
        res = rollout(cfg, load_source(source), **kw)
        return res["traj"], res["metrics"]
    return _episode


@pytest.fixture(scope="module")
def recorded_route():
    """The CVXOPT route for a whole module (``pytestmark = pytest.mark.usefixtures("recorded_route")``).

    For modules whose numbers belong to one solution of LMIs with many solutions (a fixed gamma^2 or
    rho^2, the feasibility steps of an ILMI, a degenerate optimum): the gains, and every simulation
    of them, depend on which solution a solver's path ends at.  These numbers were recorded on the
    CVXOPT route, the default before the project's IPM (``backends/ipm.py``) came first in "auto";
    the IPM's solutions of the same LMIs verify as well but are other gains.  The optima themselves
    (gamma^2, rho^2, costs) agree to 1e-6 on both routes and are asserted on the default route
    elsewhere."""
    from tsfuzzy.controllers.lmi.core import solve_options
    with solve_options(solver="CVXOPT"):
        yield


@pytest.fixture
def default_route():
    """The default route ("auto") for one test of a ``recorded_route`` module: for numbers that do
    not depend on which solution a solver ends at (feasibility verdicts with their certificates, optima)."""
    from tsfuzzy.controllers.lmi.core import solve_options
    with solve_options(solver="auto"):
        yield
