"""scripts/reproduce.py: the --quick report's table carries the numbers the seed tests assert
(tests/seeds/test_e2e_seed003.py, test_thesis_ch2_identification.py, test_seed002.py), with
verdicts computed from them; --only selects; figures lie beside the report."""
from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def reproduce():
    spec = importlib.util.spec_from_file_location("reproduce_script", ROOT / "scripts" / "reproduce.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def quick(reproduce, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert reproduce.main(["--quick", "--out", str(out)]) == 0
    return out


def _table(md: str) -> dict[str, list[str]]:
    rows = {}
    for line in md.splitlines():
        if line.startswith("| ") and not line.startswith("| id ") and not line.startswith("|---"):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            rows[cells[0]] = cells
    return rows


@pytest.mark.slow
def test_quick_report_table_matches_the_seed_tests(quick):
    md = (quick / "report.md").read_text()
    t = _table(md)
    assert {"ch2-ex232-constraints", "002-A1", "003-fig2", "003-fig3"} <= set(t)
    # Example 2.3.2: the counts test_ex232_constraint_counts asserts
    assert t["ch2-ex232-constraints"][2:6] == ["293 / 292 / 382", "293 / 292 / 382", "equal", "reproduced"]
    # seed 002 A1 = -0.8089 at 5e-5 (test_local_model_A1_reproduced_...)
    assert float(t["002-A1"][3]) == pytest.approx(-0.8089, abs=5e-5) and t["002-A1"][5] == "reproduced"
    # seed 003 Figs. 2/3 (test_gain_23_*): ||x(10 s)|| = 4.7e-10 and 1.11 (limits 25/15 N m)
    assert float(t["003-fig2"][3]) == pytest.approx(4.7e-10, rel=0.05) and t["003-fig2"][5] == "reproduced"
    assert float(t["003-fig3"][3]) == pytest.approx(1.11, rel=0.01) and t["003-fig3"][5] == "reproduced"
    # seed 001 labels and seed 002 rho0: the numbers test_seed001 / test_seed002 assert, verdict "differs"
    assert float(t["001-labels"][3]) == pytest.approx(1.3609, abs=1e-3) and t["001-labels"][5] == "differs"
    assert float(t["002-rho0"][3]) == pytest.approx(0.088568, rel=1e-4) and t["002-rho0"][5] == "differs"
    rows = {r["id"]: r for r in json.loads((quick / "report.json").read_text())}
    for i in ("003-fig2", "003-fig3"):
        assert rows[i]["run_s"] > 0 and all((quick / f).is_file() for f in rows[i]["figures"])
        assert f"]({rows[i]['figures'][0]})" in md


def test_verdicts_and_selection(reproduce):
    R = reproduce.R
    assert R.verdict(R.Result(1.0, 1.04, ("rel", 0.05))) == "reproduced"
    assert R.verdict(R.Result(1.0, 1.06, ("rel", 0.05))) == "differs"
    assert R.verdict(R.Result("x", 3.0, ("below", 2.0))) == "differs"
    assert R.verdict(R.Result(None, 3.0, ("na", None))) == "not applicable"
    assert [it.id for it in reproduce.select(["003-fig2"], False)] == ["003-fig2"]
    assert {it.id for it in reproduce.select(["seed 003"], False)} >= {"003-fig2", "003-fig3", "003-K24", "003-margin"}
    with pytest.raises(SystemExit, match="matches no item"):
        reproduce.select(["nothing-like-this"], False)
