"""scripts/design.py descriptor-hinf-tracking / plf-descriptor-hinf-tracking (thesis Ch. 5) from the
shell: the design file's PDC policy on the product-rule plant is the law (5.6)/(5.28)."""
import json

import numpy as np

from tsfuzzy.controllers.lmi.descriptor import DescriptorDesign, descriptor_control
from tsfuzzy.controllers.lmi.result import DesignResult
from tsfuzzy.controllers.pdc import PDCPolicy
from tsfuzzy.models.descriptor import descriptor_1dof, descriptor_1dof_uncertain


def test_descriptor_hinf_tracking_cli_policy_is_law_5_6(tmp_path, run_cli):
    out = tmp_path / "d.json"
    p = run_cli("design.py", "descriptor_1dof", "descriptor-hinf-tracking", "--reference", "eq4.82", "--Q", "0.1",
                "--rho2", "0.01", "--out", out)
    assert p.returncode == 0, p.stderr
    assert "Theorem 5.2" in p.stdout
    d = DesignResult.load(out)
    assert d.verified and d.bound["value"] == 0.01 and d.model.n_rules == 4       # rules (i, k): 2 x 2
    np.testing.assert_array_equal(d.params["Dr"], [[0.0], [1.0]])               # eq4.82: r = [0, 5 sin t]
    m = descriptor_1dof()
    K1, K2 = np.array(d.extras["K1_ik"]), np.array(d.extras["K2_ik"])
    law = descriptor_control(DescriptorDesign("cli", K1, K2, {}, 0.01, False, {"pairing": "all"}, None, None, m))
    pol = PDCPolicy.from_design(d)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x, xr = rng.uniform([-3, -4], [3, 4]), rng.uniform(-1, 1, 2)
        np.testing.assert_allclose(pol(np.r_[x, xr]), law(0.0, x, xr), rtol=1e-10, atol=1e-10)


def test_plf_descriptor_cli_on_a_model_file(tmp_path, run_cli):
    mf = descriptor_1dof_uncertain(general_B=False, same_premises=True, dB=0.0, input_theta=False).save(
        tmp_path / "m.json")
    out = tmp_path / "plf.json"
    p = run_cli("design.py", str(mf), "plf-descriptor-hinf-tracking", "--reference", "eq4.82", "--Q", "0.1",
                "--rho2", "0.02", "--out", out)
    assert p.returncode == 0, p.stderr
    assert "Theorem 5.8" in p.stdout and "Algorithm 5.1" in p.stdout
    d = json.loads(out.read_text())
    assert d["verification"]["passed"] and d["extras"]["sample_check"]["passed"]
    assert d["extras"]["ilmi"][-1]["plf_status"] == "feasible"
    assert np.array(d["gains"]["K1"]).shape == (2, 1, 2)          # mu^e = mu: one gain per plant rule
    assert "X11_1" in d["lyapunov"] and np.abs(d["lyapunov"]["X11_1"]).max() > 0


def test_descriptor_cli_refuses_a_plain_ts_model(tmp_path, run_cli):
    p = run_cli("design.py", "pendulum_2rule", "descriptor-hinf-tracking", "--reference", "eq4.82",
                "--out", tmp_path / "x.json")
    assert p.returncode == 2 and "unknown descriptor model 'pendulum_2rule'" in p.stderr
    assert not (tmp_path / "x.json").exists()
