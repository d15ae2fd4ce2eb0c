"""scripts/design.py ... plf-hinf-tracking (Thm 4.7 + Algorithm 4.2) from the shell.

The reference preset eq4.82 is written as r = [0, 5 sin t] with D_r = I; the thesis's (4.82) is
D_r = [0; 1], r = 5 sin t.  Both drive x_r the same way, but the H-infinity level of Thm 4.7
covers every channel of w~ = (w, r): with D_r = I the zero channel r_1 enters e_1' directly,
unmatched by the input, and Step 3 (Thm 4.6) was infeasible at every ILMI factor.  The CLI now
keeps only the channels on which the preset's r(t) is non-zero (D_r = [0; 1] here)."""
import json

import numpy as np


def test_plf_hinf_tracking_cli_designs_the_pendulum_at_table_4_2_level(tmp_path, run_cli):
    out = tmp_path / "plf.json"
    p = run_cli("design.py", "pendulum_2rule", "plf-hinf-tracking", "--reference", "eq4.82", "--Q", "100",
                "--rho2", "0.05", "--gain-limits", "0.001", "10", "--out", out)
    assert p.returncode == 0, p.stderr
    assert "Theorem 4.7" in p.stdout and "Algorithm 4.2" in p.stdout
    d = json.loads(out.read_text())
    np.testing.assert_array_equal(d["params"]["Dr"], [[0.0], [1.0]])
    assert d["verification"]["passed"] and d["bound"] == {"kind": "rho2", "value": 0.05, "minimized": False}
    h = d["extras"]["ilmi"]
    # the thesis: "a feasible solution is obtained with c = 1" -- the first factor passes here too
    assert h[0]["factor"] == 1.0 and h[0]["fixed_status"] == "feasible" and h[0]["plf_status"] == "feasible"
    assert d["extras"]["sample_check"]["passed"]
    K1 = np.array(d["gains"]["K1"])
    assert K1.shape == (2, 1, 2) and np.all(K1[:, 0, 0] > 0)   # u in kN, B < 0: K1 pushes x1 back
    from tsfuzzy.controllers.lmi import DesignResult
    d2 = DesignResult.load(out)      # the file round-trips with its ILMI history
    np.testing.assert_allclose(d2.gains["K1"], K1)
    assert d2.extras["ilmi"][0]["plf_status"] == "feasible" and d2.theorem.startswith("Theorem 4.7")


def test_plf_hinf_tracking_cli_needs_a_reference(tmp_path, run_cli):
    p = run_cli("design.py", "pendulum_2rule", "plf-hinf-tracking", "--rho2", "0.05", "--out", tmp_path / "x.json")
    assert p.returncode == 2 and "needs --reference" in p.stderr and not (tmp_path / "x.json").exists()
