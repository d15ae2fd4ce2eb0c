"""scripts/margins.py: JSON + plot of measured and certified margins; bad input is one error."""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
K23 = "[[-115.6439, -49.9782, -13.4219, -3.7453], [14.6547, -3.4203, -62.7788, -22.1846]]"


@pytest.fixture(scope="module")
def margins_cli():
    spec = importlib.util.spec_from_file_location("margins_script", ROOT / "scripts" / "margins.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_margins_cli_writes_measured_certified_and_worst_case(margins_cli, tmp_path):
    out = tmp_path / "m"
    rc = margins_cli.main(["TSFuzzy/TwoLink-v0", "--scenario", "seed003_stabilization", "--duration", "1",
                           "--gain", K23, "--model", "two_link_9rule", "--parameter", "mass", "--limit", "1.2",
                           "--resolution", "0.1", "--criterion", "not_diverged", "--worst-case", "delay_ms=0:10",
                           "--performance", "cost_J", "--mesh", "2", "--levels", "0", "--out", str(out)])
    assert rc == 0 and (out / "margins.png").is_file()
    doc = json.loads((out / "margins.json").read_text())
    g = doc["designs"]["gain1"]
    assert g["measured"]["bracket"] == [1.2, None] and "holds at both ends" in g["measured"]["message"]
    # all masses x s: B_i / s, quadratic stability certified up to s = 6.19 (controllers.margins)
    assert g["certified"]["value"] == pytest.approx(6.19, rel=0.01)
    assert g["worst_case"]["worst"] == {"delay_ms": 10.0} and len(g["worst_case"]["points"]) == 2


def test_margins_cli_needs_a_search(margins_cli, tmp_path):
    with pytest.raises(ValueError, match="give --limit"):
        margins_cli.main(["TSFuzzy/TwoLink-v0", "--gain", K23, "--out", str(tmp_path / "x")])
    with pytest.raises(ValueError, match="FIELD=lo:hi"):
        margins_cli.main(["TSFuzzy/TwoLink-v0", "--gain", K23, "--worst-case", "mass", "--out", str(tmp_path / "x")])
