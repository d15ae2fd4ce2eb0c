"""The LMI engine as a pipeline (issue 20, item 3): its modules import each other without a
circle (read from the source with ``ast``, every import, module-level or inside a function), the
back ends are one registry record per solver, and every ``solver=`` route names registered back
ends."""
import ast
from pathlib import Path

import pytest

from tsfuzzy.controllers.lmi import backends, plan
from tsfuzzy.controllers.lmi.core import SOLVERS, LMIProblem

LMI = Path(__file__).resolve().parents[2] / "controllers" / "lmi"

#: the engine: building, compiling, solving, checking (the theorem modules sit on top of it)
ENGINE = {"affine", "assemble", "attempts", "backends", "backends.clarabel", "backends.cvxopt", "backends.cvxpy",
          "backends.scs", "certificate", "chain", "compiled", "conic", "core", "errors", "options", "outcome",
          "phase1", "plan", "search", "solve", "verify"}


def module_name(path: Path) -> str:
    rel = path.relative_to(LMI).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports_of(path: Path) -> set[str]:
    """The modules of ``controllers/lmi`` that ``path`` imports (relative imports resolved)."""
    name = module_name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[:len(package) - (node.level - 1)] if node.level > 1 else list(package)
            target = ".".join(base + (node.module.split(".") if node.module else []))
            names = [".".join(filter(None, [target, a.name])) for a in node.names]
            for t in [target] + names:
                if t in ENGINE:
                    out.add(t)
    out.discard(name)
    return out


def engine_graph() -> dict[str, set[str]]:
    graph = {}
    for path in sorted(LMI.rglob("*.py")):
        name = module_name(path)
        if name in ENGINE:
            # a package's submodule importing its package's __init__ is the package importing it
            graph[name] = {t for t in imports_of(path) if not name.startswith(t + ".")}
    return graph


def test_every_engine_module_is_read():
    assert set(engine_graph()) == ENGINE


def test_no_import_circle_among_the_engine_modules():
    graph = engine_graph()
    assert "solve" in graph["core"] and "core" not in graph["search"]     # the old circle's edges
    state: dict[str, int] = {}

    def visit(m, path):
        if state.get(m) == 1:
            pytest.fail("import circle: " + " -> ".join(path[path.index(m):] + [m]))
        if state.get(m) == 2:
            return
        state[m] = 1
        for t in sorted(graph[m]):
            visit(t, path + [m])
        state[m] = 2

    for m in sorted(graph):
        visit(m, [])


def test_routes_name_registered_backends_and_the_solver_strings_stay():
    assert SOLVERS == ("AUTO", "IPM", "CVXOPT", "CLARABEL", "SCS", "CVXPY_CLARABEL", "CVXPY_SCS", "CVXOPT_GENERIC")
    for route in plan.ROUTES.values():
        assert route.plan and all(a.backend in backends.BACKENDS for a in route.plan)
    assert set(backends.BACKENDS) == {"IPM", "CVXOPT", "CVXOPT:generic", "CLARABEL", "SCS", "CVXPY:CLARABEL",
                                      "CVXPY:SCS"}
    with pytest.raises(ValueError, match="unknown solver 'MOSEK'"):
        plan.get_route("MOSEK")
    with pytest.raises(ValueError, match="unknown back end 'GUROBI'"):
        backends.get_backend("GUROBI")


def test_backend_defaults_are_read_at_each_call(monkeypatch):
    assert backends.get_backend("CVXOPT:generic").defaults() == {"refinement": 2}
    assert backends.get_backend("CVXPY:SCS").defaults()["eps_abs"] == 1e-8
    monkeypatch.setitem(backends.SOLVER_DEFAULTS, "CLARABEL", {"max_iter": 7})
    d = backends.get_backend("CLARABEL").defaults()
    d["max_iter"] = 0                                    # a copy: the registry is not changed
    assert backends.get_backend("CVXPY:CLARABEL").defaults() == {"max_iter": 7}


def test_a_route_runs_its_plan_in_order():
    """An infeasible toy on "CLARABEL": the claim of the first attempt is certified at once, so the
    plan stops there; on "auto" it is the IPM's; every attempt label is a label of the route's plan."""
    import numpy as np

    from tsfuzzy.controllers.lmi.outcome import Outcome

    for solver, first in (("CLARABEL", "CLARABEL"), ("auto", "IPM")):
        prob = LMIProblem("unstable")
        Y = prob.sym("Y", 2)
        A = np.diag([1.0, -1.0])
        prob.lmi("Y > 0", "Y", Y, sense=">")
        prob.lmi("AY + YA' < 0", "A", A @ Y + Y @ A.T, sense="<")
        sol = prob.solve(solver, raise_on_fail=False)
        assert sol.info.status == "infeasible" and sol.info.attempts[0][0] == first
        labels = {a.label for a in plan.get_route(solver).plan}
        assert all(lab.split(" (")[0] in labels for lab, _, _ in sol.info.attempts)
    assert Outcome().kind == "failed" and not Outcome().decided


def test_options_are_explicit_and_solve_options_is_a_default():
    """``SolveOptions`` passed to ``solve`` override its arguments; ``solve_options`` sets the default
    inside its block only."""
    import numpy as np

    from tsfuzzy.controllers.lmi.core import solve_options
    from tsfuzzy.controllers.lmi.options import SolveOptions, default_options

    def toy():
        prob = LMIProblem("stable")
        Y = prob.sym("Y", 2)
        prob.lmi("Y > 0", "Y", Y, sense=">")
        prob.lmi("AY + YA' < 0", "A", -2.0 * Y, sense="<")
        return prob

    assert toy().solve().info.attempts[0][0] == "IPM"
    assert toy().solve(options=SolveOptions(solver="CLARABEL")).info.attempts[0][0] == "CLARABEL"
    with solve_options(solver="CLARABEL"):
        assert default_options() == SolveOptions(solver="CLARABEL")
        sol = toy().solve()
        assert sol.info.attempts[0][0] == "CLARABEL" and sol.report.passed
        assert np.all(np.linalg.eigvalsh(sol["Y"]) > 0)
        assert toy().solve(options=SolveOptions()).info.attempts[0][0] == "IPM"    # explicit wins
    assert default_options() == SolveOptions()


def test_auto_tries_the_ipm_first_at_every_block_size():
    """"auto" is the project's IPM (plain, equilibrated), CVXOPT (plain, equilibrated), then Clarabel at every block
    size (a former shape rule put Clarabel first from 32 rows, ``plan.py``), and gives the closed-form
    optimum min t s.t. A - t I <= 0, t = lambda_max(A), on blocks up to 42 x 42, the same one to
    1e-6 as the Clarabel route."""
    import numpy as np

    rng = np.random.default_rng(3)
    auto = plan.get_route("auto")
    assert [a.backend for a in auto.plan] == ["IPM", "IPM", "CVXOPT", "CVXOPT", "CLARABEL"]
    for s in (31, 32, 42):
        M = rng.normal(size=(s, s))
        A = (M + M.T) / 2

        def solved(solver):
            prob = LMIProblem("lambda_max")
            t = prob.scalar("t")
            prob.lmi("A - t I <= 0", "A", [[A - t * np.eye(s)]], sense="<=")
            prob.minimize(t)
            sol = prob.solve(solver)
            return float(sol["t"]), sol.info.attempts

        t_auto, attempts = solved("auto")
        t_cla, _ = solved("CLARABEL")
        assert attempts[0][0] == "IPM"
        lam = np.linalg.eigvalsh(A)[-1]
        assert t_auto == pytest.approx(lam, rel=1e-6) and t_auto == pytest.approx(t_cla, rel=1e-6)
