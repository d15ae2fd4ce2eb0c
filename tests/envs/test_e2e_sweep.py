"""evaluate.py's sweep: determinism across worker counts, summary.json, heat maps."""
from __future__ import annotations

import json

import pytest

from tsfuzzy.controllers.evaluation import DesignSource, load_source
from tsfuzzy.envs.config import EpisodeConfig
from tsfuzzy.envs.grid import apply_field, parse_values
from tsfuzzy.envs.sweep import sweep

GRID = ["mass=0.9:1.1:3", "delay=0,0.03,0.045"]


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory, delay_design):
    """3 masses x 3 delays, the seed-003 delay design and the zero baseline, from x(0) = 0 with
    the seed's reference and disturbance (so the gamma^2 certificate can apply), 2 s episodes,
    once with 1 worker and once with 2."""
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_tracking", x0=[0, 0, 0, 0], t_final=2.0)
    out = {}
    for w in (1, 2):
        d = tmp_path_factory.mktemp(f"sweep_w{w}")
        res = sweep(cfg, [DesignSource(delay_design, "delay30"), load_source("zero")], GRID,
                            out_dir=d, workers=w, progress=False)
        out[w] = (d, res)
    return out


def test_results_csv_is_identical_with_one_and_two_workers(sweeps):
    (d1, r1), (d2, r2) = sweeps[1], sweeps[2]
    from tsfuzzy.models.resources import cpu_count

    # --workers is capped at the CPU count: two workers where there are two CPUs
    assert r1["summary"]["timing"]["workers"] == 1 and r2["summary"]["timing"]["workers"] == min(2, cpu_count())
    b1, b2 = (d1 / "results.csv").read_bytes(), (d2 / "results.csv").read_bytes()
    assert b1 == b2
    lines = b1.decode().splitlines()
    assert len(lines) == 1 + 2 * 9          # header + designs x grid points
    head = lines[0].split(",")
    for col in ("episode", "design", "mass", "delay", "seed", "ise", "iae", "control_energy", "cost_J",
                "max_abs_u", "final_error", "converged", "diverged", "certificate_kind", "certificate_bound",
                "certificate_measured", "certificate_holds", "certificate_applies", "certificate_reasons"):
        assert col in head
    # distinct physics per grid point: the 9 episodes of the design have 9 different costs
    rows = r1["rows"][:9]
    assert len({r["cost_J"] for r in rows}) == 9
    assert [(r["mass"], r["delay"]) for r in rows] == [(m, t) for m in (0.9, 1.0, 1.1) for t in (0.0, 0.03, 0.045)]


def test_summary_reports_where_the_certificate_held_failed_or_did_not_apply(sweeps):
    d, res = sweeps[1]
    summ = json.loads((d / "summary.json").read_text())
    s = summ["designs"]["delay30"]
    assert s["certificate_kind"] == "gamma2" and s["episodes"] == 9
    # applies only at the nominal masses with a delay within tau_bar = 30 ms
    assert s["held_at"] == [{"mass": 1.0, "delay": 0.0}, {"mass": 1.0, "delay": 0.03}]
    assert s["failed_at"] == []
    c = s["counts"]
    assert c["certificate_applied"] == 2 and c["applied_and_held"] == 2 and c["applied_and_failed"] == 0
    assert c["not_applicable_but_held"] == 7       # measured ratio below gamma^2 everywhere on this grid
    pts = {(p["grid"]["mass"], p["grid"]["delay"]): p for p in s["points"]}
    assert any("tau_bar" in r for r in pts[(1.0, 0.045)]["reasons_not_applicable"])
    assert any("m2 = 0.9" in r for r in pts[(0.9, 0.0)]["reasons_not_applicable"])
    # the zero baseline has no certificate and falls
    z = summ["designs"]["zero"]
    assert z["certificate_kind"] == "none" and z["counts"]["certificate_applied"] == 0
    assert len(z["diverged_at"]) == 9
    assert summ["grid"] == {"mass": [0.9, 1.0, 1.1], "delay": [0.0, 0.03, 0.045]}


def test_heat_maps_are_written_per_design(sweeps):
    d, res = sweeps[2]
    for name in ("heatmap_delay30.png", "heatmap_zero.png"):
        p = d / name
        assert p.exists() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
    assert not list(d.parent.glob(".*partial"))      # the staging folder is gone


def test_grid_field_errors(tmp_path):
    base = EpisodeConfig("TSFuzzy/TwoLink-v0", t_final=0.5)
    for bad, msg in (("foo=1:2:3", "unknown grid field 'foo'"), ("mass.foo=1,2", "no perturbable 'foo'"),
                     ("params.nope=1", "no parameter 'nope'"), ("delay.nope=0.01", "unknown field"),
                     ("mass=1:2", "lo:hi:n"), ("delay=0.0005", "multiple of physics_dt")):
        with pytest.raises(ValueError, match=msg):
            sweep(base, [load_source("zero")], [bad], out_dir=tmp_path / "never", progress=False)
    assert list(tmp_path.iterdir()) == []          # nothing written, not even the folder
    assert parse_values("0.8:1.2:5") == pytest.approx([0.8, 0.9, 1.0, 1.1, 1.2])
    assert parse_values("0,24,30") == [0.0, 24.0, 30.0]
    kw = apply_field({}, "perturbation.scale.link2", 1.3, {"perturbable": ("link1", "link2")})
    assert kw == {"perturbation": {"scale": {"link2": 1.3}}}
    assert apply_field({"delay": {"tau": 0.0, "history": 1.0}}, "delay", 0.024, {})["delay"]["tau"] == 0.024
