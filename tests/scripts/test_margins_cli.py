"""scripts/margins.py: JSON + plot of measured and certified margins; bad input is one error."""
from __future__ import annotations

import json

import pytest

from tsfuzzy.models.printed.seed003 import K23 as K23_PRINTED

K23 = json.dumps(K23_PRINTED.tolist())       # the seed 003 gain (23) on the command line


@pytest.fixture(scope="module")
def margins_cli():
    from tsfuzzy.scripts import margins
    return margins


def test_margins_cli_writes_measured_certified_and_worst_case(margins_cli, tmp_path):
    out = tmp_path / "m"
    rc = margins_cli.main(["TSFuzzy/TwoLink-v0", "--scenario", "seed003_stabilization", "--t-final", "1",
                           "--gain", K23, "--model", "two_link_9rule", "--parameter", "mass", "--limit", "1.2",
                           "--resolution", "0.1", "--criterion", "not_diverged", "--worst-case", "delay=0:0.01",
                           "--performance", "cost_J", "--mesh", "2", "--levels", "0", "--out", str(out)])
    assert rc == 0 and (out / "margins.png").is_file()
    doc = json.loads((out / "margins.json").read_text())
    g = doc["designs"]["gain1"]
    m = g["margins"]["mass"]
    assert m["measured"]["bracket"] == [1.2, None] and "holds at both ends" in m["measured"]["message"]
    # all masses x s: B_i / s, quadratic stability certified up to s = 6.19, Thm 4.1 over the
    # norm-bounded box (a full 2x2 F: more conservative) up to 3.28 (controllers.margins)
    quad, rob = m["certified"]
    assert quad["value"] == pytest.approx(6.19, rel=0.01) and rob["value"] == pytest.approx(3.28, rel=0.01)
    assert g["worst_case"]["worst"] == {"delay": 0.01} and len(g["worst_case"]["points"]) == 2
    assert g["worst_case"]["method"] == "subdivision"


def test_margins_cli_several_parameters_per_body_and_scipy_worst_case(margins_cli, tmp_path, capsys):
    out = tmp_path / "p"
    rc = margins_cli.main(["TSFuzzy/TwoLink-v0", "--scenario", "seed003_stabilization", "--t-final", "1",
                           "--gain", K23, "--model", "two_link_9rule", "--parameter", "mass.link2",
                           "--parameter", "mass.link1", "--limit", "1.2", "--limit", "0.8", "--resolution", "0.1",
                           "--criterion", "not_diverged", "--worst-case", "delay=0:0.01", "--performance", "cost_J",
                           "--mesh", "2", "--worst-method", "direct", "--max-evals", "2", "--out", str(out)])
    assert rc == 0
    g = json.loads((out / "margins.json").read_text())["designs"]["gain1"]
    up, down = g["margins"]["mass.link2"], g["margins"]["mass.link1"]
    assert [c["label"] for c in up["certified"]] == ["Thm 4.1 (norm-bounded box)"]
    assert up["certified"][0]["value"] == pytest.approx(2.81, rel=0.01)           # link 2 in [1, s]
    assert down["certified"][0]["parameter"] == "mass_scale.link1_down"
    assert down["certified"][0]["value"] == pytest.approx(0.753, rel=0.01)         # link 1 in [s, 1]
    assert down["measured"]["bracket"] == [0.8, None]
    assert g["worst_case"]["method"] == "direct" and 2 < len(g["worst_case"]["points"]) <= 2 + 2
    table = capsys.readouterr().out
    assert "certified vs measured" in table and "mass.link2" in table and "2.81" in table


def test_margins_cli_needs_a_search(margins_cli, tmp_path):
    with pytest.raises(ValueError, match="give --limit"):
        margins_cli.main(["TSFuzzy/TwoLink-v0", "--gain", K23, "--out", str(tmp_path / "x")])
    with pytest.raises(ValueError, match="once per --parameter"):
        margins_cli.main(["TSFuzzy/TwoLink-v0", "--gain", K23, "--parameter", "mass", "--parameter", "delay",
                          "--parameter", "mass.link1", "--limit", "1", "--limit", "2", "--out", str(tmp_path / "x")])
    with pytest.raises(ValueError, match="FIELD=lo:hi"):
        margins_cli.main(["TSFuzzy/TwoLink-v0", "--gain", K23, "--worst-case", "mass", "--out", str(tmp_path / "x")])


def test_margins_cli_delay_in_seconds_is_the_grid_name_with_its_certificate(margins_cli, tmp_path):
    """--parameter delay (s, as in --grid) searches and certifies the same margin as delay_ms did:
    seed 003 eq. (18) certifies K(23) up to 11.17 ms (controllers.margins)."""
    out = tmp_path / "d"
    rc = margins_cli.main(["TSFuzzy/TwoLink-v0", "--scenario", "seed003_stabilization", "--t-final", "0.3",
                           "--gain", K23, "--model", "two_link_9rule", "--parameter", "delay", "--limit", "0.004",
                           "--resolution", "0.002", "--criterion", "not_diverged", "--out", str(out)])
    assert rc == 0
    m = json.loads((out / "margins.json").read_text())["designs"]["gain1"]["margins"]["delay"]
    (c,) = m["certified"]
    assert c["value"] == pytest.approx(0.01117, rel=0.02) and c["value_in_unit"] == c["value"]
    assert m["measured"]["bracket"] == [0.004, None]
