"""One certified story (controllers.coverage): the sweep (local and vector backends), the margin
search and the margin report judge the same gains at the same point the same way.

The cart-pole's Thm 4.1 design on the seed's 2-state model (decay rate 0.3254) certifies, with
its gains fixed, a delay up to tau* (seed 003 eq. (18), nominal masses) and every mass times s
up to s* (quadratic stability of B_i/s) -- the numbers scripts/margins.py prints.  Every sweep
cell inside that box is "certified" (a stability claim, checked on MuJoCo) and holds; every cell
outside it is "not covered", its reason naming the certified number.  One (d2, d3) pair keeps
the LMIs to a few seconds; short episodes (3 s), no rail (the model has no cart).
"""
from __future__ import annotations

import json

import pytest

from tsfuzzy.controllers.evaluation import DesignSource
from tsfuzzy.controllers.lmi.robust import robust_stabilize
from tsfuzzy.envs.config import EpisodeConfig
from tsfuzzy.envs.margins import EnvProbe, margin
from tsfuzzy.envs.sweep import sweep
from tsfuzzy.envs.testbed import rollout, summary_line
from tsfuzzy.models.library import get_model

D_GRID = [(0.1, 0.1)]


@pytest.fixture(scope="module")
def design():
    return robust_stabilize(get_model("cartpole_5rule"))


@pytest.fixture(scope="module")
def cfg():
    return EpisodeConfig("TSFuzzy/CartPole-v0", x0=[0.5, 0.0], t_final=3.0, extra={"rail": False})


@pytest.fixture(scope="module")
def source(design):
    return DesignSource(design, "thm41", margin_d_grid=D_GRID)


def _cells(summary):
    d = summary["designs"]["thm41"]
    return d, {tuple(p["grid"].values()): p for p in d["points"]}


def test_delay_cells_inside_the_certified_margin_are_certified_and_hold(tmp_path, cfg, source):
    from tsfuzzy.scripts.margins import _certified

    res = sweep(cfg, [source], ["delay=0,0.05,0.12"], out_dir=tmp_path / "local", workers=1, progress=False)
    tau = source.margins.delay(False)["value"]
    # the margin report's number is the cached one the sweep judged against
    rep = _certified("delay", source.margin_certificates(), 0.0, 0.2)
    assert rep[0]["value"] == tau and 0.05 < tau < 0.12
    d, cells = _cells(res["summary"])
    assert d["certified_at"] == [{"delay": 0.0}, {"delay": 0.05}] and d["not_covered_at"] == [{"delay": 0.12}]
    assert d["counts"]["certified"] == 2 and d["counts"]["certificate_failed"] == 0
    assert cells[(0.05,)]["covered_by"][0].startswith(f"delay 0.05 s within the certified {tau:.4g} s")
    out = cells[(0.12,)]["reasons_not_applicable"]
    assert any(r.startswith(f"not covered: delay 0.12 s exceeds the certified {tau:.4g} s") for r in out), out
    assert d["margins"]["delay"]["value"] == tau
    # the vector backend: the same rows, byte for byte
    sweep(cfg, [source], ["delay=0,0.05,0.12"], out_dir=tmp_path / "vector", backend="vector", progress=False)
    assert (tmp_path / "local" / "results.csv").read_bytes() == (tmp_path / "vector" / "results.csv").read_bytes()
    # the measured margin of the verdict "certified" is the certified bound, on the lattice
    m = margin(EnvProbe(cfg, source), "delay", 0.0, 0.12, criterion="certified", resolution=0.01)
    assert m.bracket[0] <= tau < m.bracket[1] and m.bracket[1] - m.bracket[0] <= 0.01 + 1e-12


def test_mass_cells_inside_the_certified_box_are_certified_and_hold(tmp_path, cfg, source):
    res = sweep(cfg, [source], ["mass=1.2,1.5"], out_dir=tmp_path / "m", workers=1, progress=False)
    s_up = source.margins.best_mass("all", "up")["value"]
    assert 1.2 < s_up < 1.5
    d, cells = _cells(res["summary"])
    assert d["certified_at"] == [{"mass": 1.2}] and d["not_covered_at"] == [{"mass": 1.5}]
    assert cells[(1.2,)]["covered_by"][0].startswith("mass scale 1.2 within the certified")
    assert any(r.startswith(f"not covered: mass scale 1.5 exceeds the certified {s_up:.4g}")
               for r in cells[(1.5,)]["reasons_not_applicable"])
    rows = {r["mass"]: r for r in res["rows"]}
    assert rows[1.2]["certificate_kind"] == "stable" and rows[1.2]["certificate_holds"] is True
    assert rows[1.2]["certificate_measured"] < 1.0
    summ = json.loads((tmp_path / "m" / "summary.json").read_text())
    assert summ["designs"]["thm41"]["margins"]["mass.up"][0]["value"] == s_up


def test_rollout_reports_the_same_verdict_and_prints_the_decay_rate_as_at_least(cfg, source):
    import dataclasses

    nominal = rollout(cfg, source, plot=False, transient=2.0)["metrics"]
    c = nominal["certificate"]
    assert c["kind"] == "decay_rate" and c["applies"] and c["holds"] and c["verdict"] == "certified"
    assert c["measured"] >= c["bound"]
    text = summary_line(nominal)
    assert f"measured {c['measured']:.4g} >= bound {c['bound']:.4g}" in text and "<= bound" not in text
    assert "tracks: yes" in text and "saturated steps: 0 of 3000" in text and "cart: max |position|" in text
    assert nominal["tracks"] is True and nominal["cart_max_abs_position"] > 1.0      # the cart drifts
    delayed = rollout(dataclasses.replace(cfg, delay=0.12), source, plot=False)["metrics"]["certificate"]
    assert delayed["verdict"] == "not covered" and delayed["applies"] is False
    assert any("exceeds the certified" in r for r in delayed["reasons"])
    # with the env's rail (+-2.4 m) the 2-state design's cart leaves it: not covered, the rail named
    railed = rollout(dataclasses.replace(cfg, extra={}), source, plot=False)["metrics"]
    assert railed["divergence_reason"].startswith("rail: cart at x = ")
    assert railed["certificate"]["verdict"] == "not covered"
    assert any("end of the cart's rail" in r for r in railed["certificate"]["reasons"])
