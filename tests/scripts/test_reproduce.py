"""scripts/reproduce.py (tsfuzzy.reproduction.report): the --quick report's table carries the numbers
the seed tests assert (tests/seeds/), with verdicts computed from them; the published values are read
from models.printed, where the printed data lives once; --only selects; figures lie beside the report."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tsfuzzy.models.plants.buck import BuckParams
from tsfuzzy.models.printed import thesis_2_models
from tsfuzzy.models.printed.seed002 import PRINTED as S002
from tsfuzzy.models.printed.thesis_2_5 import BUCK_A, BUCK_B, BUCK_DB
from tsfuzzy.reproduction import report

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def reproduce():
    return report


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


def _num(cell: str) -> np.ndarray:
    """A report cell as numbers: '0.0412' or a column '[16.183, 15.556, ...]'."""
    return np.array([float(x) for x in cell.strip("[]").split(",")])


@pytest.mark.slow
def test_quick_report_table_matches_the_seed_tests(quick, reproduce):
    md = (quick / "report.md").read_text()
    t = _table(md)
    R = reproduce.R
    quick_ids = {it.id for it in R.ITEMS if it.quick}
    assert set(t) == quick_ids and "error" not in {c[5] for c in t.values()}

    def check(i, published, tol, verdict):
        """published cell = the seed constant, the tolerance of the seed test, and the verdict follows."""
        c = t[i]
        if isinstance(published, str):
            assert c[2] == published, i
        else:
            np.testing.assert_allclose(_num(c[2]), np.ravel(published), rtol=1e-4, err_msg=i)
        assert c[4] == tol and c[5] == verdict, (i, c)
        if c[3][:1] not in "[-0123456789":
            return c[3]
        return _num(c[3]) if c[3].startswith("[") else float(c[3])

    T21 = thesis_2_models.TABLE_2_1
    # Example 2.3.2: the counts test_ex232_constraint_counts asserts
    assert t["ch2-ex232-constraints"][2:6] == ["293 / 292 / 382", "293 / 292 / 382", "equal", "reproduced"]
    # Table 2.1 (test_table_2_1): a21 0.7 %, b21 and delta b21 1.2e-4, delta a21 3 % (rules 1, 5 on the optimal face:
    # rules 1, 5 on the optimal face, "explained"), delta a22 of rules 2-4 within 0.0011 (rules 1, 5: 0, "explained")
    a21 = check("ch2-t2.1-a21", T21[:, 0], "rel 0.007", "reproduced")
    np.testing.assert_allclose(a21, T21[:, 0], rtol=0.007)
    np.testing.assert_allclose(check("ch2-t2.1-b21", T21[:, 2], "abs 0.00012", "reproduced"), T21[:, 2], atol=1.2e-4)
    np.testing.assert_allclose(check("ch2-t2.1-db21", T21[:, 5], "abs 0.00012", "reproduced"), T21[:, 5], atol=1.2e-4)
    da21 = check("ch2-t2.1-da21", T21[:, 3], "rel 0.03", "explained")
    np.testing.assert_allclose(da21[1:4], T21[1:4, 3], rtol=0.03)
    da22 = check("ch2-t2.1-da22", T21[:, 4], "abs 0.0011", "explained")
    np.testing.assert_allclose(da22[1:4], T21[1:4, 4], atol=0.0011)
    assert da22[0] == da22[4] == 0.0
    assert t["ch2-t2.1-bb-time"][5] == "not applicable" and float(t["ch2-t2.1-bb-time"][3]) > 0
    # buck (test_buck_sec_2_5_2): B to 2e-5, A12 = -1/L, delta B = 3 V / L against the printed 211.5 / 209.9
    check("ch2-buck-B", BUCK_B, "rel 2e-05", "reproduced")
    check("ch2-buck-A12", [BUCK_A[0, 1]] * 2, "rel 0.0005", "reproduced")
    L = BuckParams().L
    np.testing.assert_allclose(check("ch2-buck-dB", BUCK_DB, "rel 0.05", "explained"), 3.0 / L, rtol=1e-4)
    # Table 2.5 (test_table_2_5_tora): its absolute tolerances per column
    for col, tol, v in (("a23", "abs 0.02", "reproduced"), ("a41", "abs 0.01", "reproduced"),
                        ("a43", "abs 0.01", "explained"), ("b41", "abs 0.005", "reproduced")):
        assert t[f"ch2-t2.5-{col}"][4:6] == [tol, v]
    # Thm 4.4 (test_thm_4_4_min_gamma2_...): 0.087 within 5 %; Thm 4.6 (test_thm_4_6_...): 0.0286, not 0.0326
    g2 = check("thm4.4-gamma2", 0.087, "rel 0.05", "reproduced")
    assert g2 == pytest.approx(0.087, rel=0.05)
    rho2 = check("thm4.6-rho2", 0.0326, "rel 0.05", "differs")
    assert rho2 == pytest.approx(0.0286, rel=0.02)
    # Table 4.2 printed PLF gains (test_table_4_2_printed_plf_gains_pass_thm_4_7_at_0_05): 0.0412 < 0.05
    assert check("table4.2-plf", 0.05, "< 0.05", "reproduced") == pytest.approx(0.0412, rel=0.03)
    # the printed P(theta) of Tables 4.1 / 4.2 violate (4.38) / (4.69) (test_table_4_1_printed_plf_gains_...: > 0.05)
    assert check("table4.1-printed-P", "P(theta) certifies 0.1", "< 0", "explained") > 0.05
    assert check("table4.2-printed-P", "P(theta) certifies 0.05", "< 0", "explained") > 0
    # Ch. 5 (test_thesis_ch5.py): the printed point fails at phi = 4 (lambda_max 13.46), Fig. 5.1 tracks,
    # Table 5.4's dE makes E singular
    lam = check("ch5-ex5.23-printed", "satisfies Thm 5.2", "< 0", "explained")
    assert lam == pytest.approx(13.46, abs=0.05)
    assert t["ch5-ex5.23-design"][2:6] == ["feasible", "feasible", "equal", "reproduced"]
    assert t["ch5-fig5.1"][5] == "reproduced" and float(t["ch5-fig5.1"][3]) < 0.03
    assert t["ch5-t5.4-dE"][5] == "explained" and float(t["ch5-t5.4-dE"][3]) < 0
    # Sec. 5.7.1 (test_thesis_ch5_uncertain.py): the printed PLF point holds at 1e-3 (max eig -9.84e-4), the
    # multiconvexity conditions (5.79) fail (largest lambda_min -3.81e4)
    lev = check("ch5-5.7.1-plf-level", "certifies rho^2 = 0.001", "< 0", "reproduced")
    assert lev == pytest.approx(-9.84e-4, abs=1e-5)
    mc = check("ch5-5.7.1-multiconvexity", "Pi_li >= 0 (Thm 5.8)", "> 0", "explained")
    assert mc == pytest.approx(-3.81e4, rel=0.01)
    # seed 002 A1 = -0.8089 at 5e-5, A2 = -11.9012 (the secant at 30 mV), sigma >= 9.25 (test_local_model_A1_...)
    assert float(check("002-A1", S002["A1"], "abs 5e-05", "reproduced")) == pytest.approx(S002["A1"], abs=5e-5)
    assert float(check("002-A2", S002["A2"], "abs 5e-05", "explained")) == pytest.approx(-11.9012, abs=1e-3)
    assert float(check("002-sigma", S002["sigma"], "rel 0.05", "explained")) >= 9.25
    # seed 002 rho0 (test_rho0_0440_is_below_a_gain_independent_lower_bound_of_27): bound 0.088568
    assert float(check("002-rho0", S002["rho0"], "rel 0.05", "explained")) == pytest.approx(0.088568, rel=1e-4)
    assert t["002-rho0-squared"][4:6] == ["< 0.209762", "reproduced"]
    # seed 003 Figs. 2/3 (test_gain_23_*): ||x(10 s)|| = 4.7e-10 and 1.11 (limits 25/15 N m)
    assert float(t["003-fig2"][3]) == pytest.approx(4.7e-10, rel=0.05) and t["003-fig2"][5] == "reproduced"
    assert float(t["003-fig3"][3]) == pytest.approx(1.11, rel=0.01) and t["003-fig3"][5] == "reproduced"
    # seed 001 labels (test_printed_labels_cannot_stabilize_rule_1_...): 1.3609, verdict "explained";
    # the swapped labels' nonlinear loop converges (test_nonlinear_loop_from_x0_converges_only_with_swapped_labels)
    assert float(t["001-labels"][3]) == pytest.approx(1.3609, abs=1e-3) and t["001-labels"][5] == "explained"
    assert float(t["001-nonlinear"][3]) < 0.1 and t["001-nonlinear"][5] == "reproduced"
    # the reading the common P decides (test_one_change_readings_and_the_common_P_that_decides)
    assert t["001-common-P"][3] == "K1 = -[21.4222, 2.287]" and t["001-common-P"][5] == "not applicable"
    assert float(t["001-printed-P"][3]) > 160 and t["001-printed-P"][5] == "explained"
    # every row's verdict is the one its published value, ours and tolerance give
    rows = {r["id"]: r for r in json.loads((quick / "report.json").read_text())}
    for i, r in rows.items():
        assert r["run_s"] > 0 and r["tolerance"] == t[i][4]
    for i in ("003-fig2", "003-fig3"):
        assert all((quick / f).is_file() for f in rows[i]["figures"])
        assert f"]({rows[i]['figures'][0]})" in md


def test_verdicts_and_selection(reproduce):
    R = reproduce.R
    assert R.verdict(R.Result(1.0, 1.04, ("rel", 0.05))) == "reproduced"
    assert R.verdict(R.Result(1.0, 1.06, ("rel", 0.05))) == "differs"
    assert R.verdict(R.Result("x", 3.0, ("below", 2.0))) == "differs"
    assert R.verdict(R.Result(None, 3.0, ("na", None))) == "not applicable"
    # table columns: every entry within the tolerance
    assert R.verdict(R.Result([1.0, 2.0], [1.01, 2.02], ("rel", 0.011))) == "reproduced"
    assert R.verdict(R.Result([1.0, 2.0], [1.01, 2.1], ("rel", 0.011))) == "differs"
    with pytest.raises(ValueError, match="different shapes"):
        R.verdict(R.Result([1.0, 2.0], [1.0], ("abs", 0.1)))
    assert reproduce._fmt([16.2703, -0.0]) == "[16.27, -0]" and reproduce._fmt(0.5) == "0.5"
    assert R.column([-0.0, 1.5]) == [0.0, 1.5]
    assert [it.id for it in reproduce.select(["003-fig2"], False)] == ["003-fig2"]
    assert {it.id for it in reproduce.select(["seed 003"], False)} >= {"003-fig2", "003-fig3", "003-K24", "003-margin",
                                                                       "003-K1-K9"}
    assert {it.id for it in reproduce.select(["Table 2.1"], True)} == {"ch2-t2.1-a21", "ch2-t2.1-b21", "ch2-t2.1-db21",
                                                                       "ch2-t2.1-da21", "ch2-t2.1-da22"}
    from tsfuzzy.envs.cli import CLIError

    with pytest.raises(CLIError, match="matches no item"):     # the CLI's exit status 2
        reproduce.select(["nothing-like-this"], False)


def test_registry_is_a_package_of_small_modules(reproduce):
    """The items are the installed package tsfuzzy.reproduction.items (imported, not loaded by path); ids
    are unique (module sizes: tests/test_module_size.py)."""
    R = reproduce.R
    assert R.__name__ == "tsfuzzy.reproduction.items"
    assert Path(R.__file__).resolve() == ROOT / "reproduction" / "items" / "__init__.py"
    ids = [it.id for it in R.ITEMS]
    assert len(ids) == len(set(ids)) and len(ids) >= 60
    with pytest.raises(ValueError, match="duplicate reproduce item id"):
        R.item("003-fig2", "x", "y")


def test_no_test_loads_a_module_by_path():
    """Tests import the package (or run a script as a program); none executes a file by its path."""
    loaders = ("spec_from_file_" + "location", "run" + "py.", "Source" + "FileLoader", "exec(" + "open(")
    for f in (ROOT / "tests").rglob("*.py"):
        text = f.read_text()
        assert not any(x in text for x in loaders), f


def test_script_is_a_front_end_with_the_same_exit_codes(tmp_path):
    """scripts/reproduce.py runs the package's main: --list exits 0 with every item, a bad --only is
    exit status 2 with one line and nothing written."""
    run = lambda *a: subprocess.run([sys.executable, str(ROOT / "scripts" / "reproduce.py"), *a],  # noqa: E731
                                    capture_output=True, text=True, timeout=120, cwd=ROOT)
    out = run("--list")
    assert out.returncode == 0 and len(out.stdout.splitlines()) == len(report.R.ITEMS)
    bad = run("--only", "nothing-like-this", "--out", str(tmp_path / "r"))
    assert bad.returncode == 2 and "matches no item" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "r").exists()


def test_workers_give_the_serial_report(tmp_path):
    """--workers 2 (spawned processes, the shared design cache) gives the serial run's rows -- numbers,
    verdicts, explanations, figures, in the report's order -- but for the run times: Table 2.1's items
    share the cached branch-and-bound data and LP fits across the two workers; the measured-time items
    (``ch2-t2.1-bb-time``, ``ch2-t2.1-lp-time``: ours is a run time) are compared by their kind only."""
    sel = ["Table 2.1", "ch2-t2.1-bb-time", "ch2-t2.1-lp-time", "001-labels", "003-fig2"]
    rows = {}
    for w in (1, 2):
        out = tmp_path / f"w{w}"
        assert report.main(["--only", *sel, "--workers", str(w), "--out", str(out)]) == 0
        rows[w] = json.loads((out / "report.json").read_text())
    timed = {"ch2-t2.1-bb-time", "ch2-t2.1-lp-time"}
    strip = lambda r: {k: v for k, v in r.items() if k != "run_s" and not (r["id"] in timed and k == "ours")}  # noqa: E731
    assert [r["id"] for r in rows[2]] == [r["id"] for r in rows[1]] and len(rows[1]) == 9
    assert [strip(r) for r in rows[2]] == [strip(r) for r in rows[1]]
    assert all(isinstance(r["ours"], float) and r["ours"] > 0 for r in rows[2] if r["id"] in timed)
    with pytest.raises(ValueError, match="workers must be >= 1, got 0"):
        report.run([], tmp_path, workers=0)
    from tsfuzzy.envs.cli import CLIError

    with pytest.raises(CLIError, match="--workers must be >= 1, got 0"):     # the CLI's exit status 2
        report.main(["--only", "001-labels", "--workers", "0", "--out", str(tmp_path / "w0")])
    assert not (tmp_path / "w0").exists()
