"""scripts/design.py ... hinf-tracking (Thm 4.6, fixed LF) takes D_r as the thesis does.

The preset eq4.82 is written as r = [0, 5 sin t] with D_r = I; the thesis's (4.82) is D_r = [0; 1],
r = 5 sin t, and Sec. 4.5.2 uses it for the fixed-LF design too (printed min rho^2 = 0.0326).  The
rho^2 of Thm 4.6 bounds every channel of w~ = (w, r): with D_r = I the zero channel r_1 enters
e_1' unmatched by the input and the minimum is 101.6 (measured below), not a tracking level at
all.  The CLI keeps only the non-zero reference channels (``_plf_reference_input``), as it does
for plf-hinf-tracking (tests/scripts/test_cli_plf_tracking.py)."""
import json

import numpy as np
import pytest

AR_482 = np.array([[0.0, 1.0], [-4.0, -3.0]])


def test_hinf_tracking_cli_uses_dr_0_1_and_reproduces_the_library_minimum(tmp_path, run_cli):
    from tsfuzzy.controllers.lmi import hinf_tracking
    from tsfuzzy.models.library import get_model
    out = tmp_path / "ht.json"
    p = run_cli("design.py", "pendulum_2rule", "hinf-tracking", "--reference", "eq4.82", "--Q", "100",
                "--gain-limits", "0.001", "10", "--out", out)
    assert p.returncode == 0, p.stderr
    d = json.loads(out.read_text())
    np.testing.assert_array_equal(d["params"]["Dr"], [[0.0], [1.0]])
    assert d["verification"]["passed"] and d["bound"]["minimized"]
    m = get_model("pendulum_2rule")
    lib = hinf_tracking(m, AR_482, 100 * np.eye(2), Dr=np.array([[0.0], [1.0]]), gain_limits=(0.001, 10.0))
    # the same problem as the library call with the thesis's D_r (0.0286; printed 0.0326, see
    # tests/seeds/test_thesis_ch4_readings.py), to the solver's tolerance
    assert d["bound"]["value"] == pytest.approx(lib.bound["value"], rel=1e-4)
    assert d["bound"]["value"] == pytest.approx(0.0286, rel=0.02)
    # what the old CLI computed (D_r = I): the zero reference channel dominates the level
    eye = hinf_tracking(m, AR_482, 100 * np.eye(2), gain_limits=(0.001, 10.0))
    assert eye.bound["value"] == pytest.approx(101.6, rel=0.02)


def test_hinf_tracking_cli_given_level_keeps_dr(tmp_path, run_cli):
    out = tmp_path / "ht05.json"
    p = run_cli("design.py", "pendulum_2rule", "hinf-tracking", "--reference", "eq4.82", "--Q", "100",
                "--rho2", "0.05", "--gain-limits", "0.001", "10", "--out", out)
    assert p.returncode == 0, p.stderr
    d = json.loads(out.read_text())
    np.testing.assert_array_equal(d["params"]["Dr"], [[0.0], [1.0]])
    assert d["bound"]["value"] == 0.05 and not d["bound"]["minimized"] and d["verification"]["passed"]
