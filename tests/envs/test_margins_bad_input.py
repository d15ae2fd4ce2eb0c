"""Bad input to the margin and worst-case searches (envs.margins): a clear ValueError naming the
value, or -- for criteria that hold everywhere / nowhere -- the bracket with a message after two
probes, never a loop.  A fake probe (no physics) makes these instant."""
from __future__ import annotations

import math

import pytest

from tsfuzzy.envs.margins import criterion, margin, worst_case


class Fake:
    """metrics of a loop that holds for value < threshold (or as told)"""

    physics_dt = 1e-3

    def __init__(self, threshold=5.0, key="mass"):
        self.threshold, self.key, self.episodes = threshold, key, 0

    def __call__(self, points):
        self.episodes += len(points)
        out = []
        for p in points:
            ok = p[self.key] < self.threshold
            out.append({"converged": ok, "diverged": not ok, "error_after_transient": 0.0 if ok else 9.0,
                        "envelope_ratio": 0.5, "completed": ok,
                        "certificate": {"kind": "gamma2", "output_energy": p[self.key], "holds": ok}})
        return out


def test_margin_bad_numbers_are_errors_naming_the_value():
    p = Fake()
    for kw, match in ((dict(resolution=0.0), "resolution must be a positive number"),
                      (dict(resolution=-1.0), "resolution must be a positive number"),
                      (dict(points_per_round=0), "points_per_round must be >= 1"),
                      (dict(fixed={"mass": 1.0}), "both the searched parameter and a fixed one")):
        with pytest.raises(ValueError, match=match):
            margin(p, "mass", 1.0, 3.0, **kw)
    with pytest.raises(ValueError, match="margin start must be a finite number"):
        margin(p, "mass", math.nan, 3.0)
    with pytest.raises(ValueError, match="margin limit must be a finite number"):
        margin(p, "mass", 1.0, math.inf)
    with pytest.raises(ValueError, match="delays are >= 0"):
        margin(Fake(key="delay"), "delay", 0.0, -0.005)
    with pytest.raises(ValueError, match="criterion must be a name or a callable"):
        margin(p, "mass", 1.0, 3.0, criterion=3)
    with pytest.raises(ValueError, match="use energy<=B with a number"):
        criterion("energy<=lots")
    with pytest.raises(ValueError, match="positive number"):
        criterion("energy<=0")
    assert p.episodes == 0                               # nothing ran for bad input


def test_energy_criterion_needs_an_hinf_certificate():
    _, ok = criterion("energy<=2")
    assert ok({"completed": True, "certificate": {"kind": "gamma2", "output_energy": 1.0}})
    assert not ok({"completed": False, "certificate": {"kind": "gamma2", "output_energy": 1.0}})  # ended early
    assert not ok({"completed": True, "certificate": {"kind": "rho2", "error_energy": 3.0}})
    with pytest.raises(ValueError, match="needs an H-infinity certificate"):
        ok({"completed": True, "certificate": {"kind": "J0", "measured": 1.0}})


def test_criteria_that_hold_everywhere_or_nowhere_stop_after_two_probes_downwards_too():
    r = margin(Fake(threshold=100.0), "mass", 1.0, 0.1, resolution=0.05)      # downwards, holds everywhere
    assert r.bracket == (0.1, None) and r.episodes == 2 and "holds at both ends" in r.message
    r = margin(Fake(threshold=0.5), "mass", 1.0, 3.0)                          # holds nowhere
    assert r.value is None and r.bracket == (None, 1.0) and r.episodes == 2 and "fails already at start" in r.message
    r = margin(Fake(threshold=2.0), "mass", 1.0, 3.0, resolution=0.1)
    assert r.bracket == (pytest.approx(1.9), pytest.approx(2.0)) and r.episodes <= 2 + 5


def test_worst_case_bad_boxes():
    p = Fake()
    for box, match in (({}, "empty perturbation box"), ({"mass": (2.0, 1.0)}, "need finite lo <= hi"),
                       ({"mass": (1.0, math.inf)}, "need finite lo <= hi"), ({"mass": 3.0}, "give \\(lo, hi\\)"),
                       ({"mass": (1.0, 2.0, 3.0)}, "give \\(lo, hi\\)")):
        with pytest.raises(ValueError, match=match):
            worst_case(p, box, performance="error_after_transient")
    with pytest.raises(ValueError, match="mesh must be >= 2"):
        worst_case(p, {"mass": (1.0, 2.0)}, performance="error_after_transient", mesh=1)
    with pytest.raises(ValueError, match="unknown performance metric"):
        worst_case(p, {"mass": (1.0, 2.0)}, performance="nope")
    # a box of one point: one evaluation, whatever the method
    for method in ("subdivision", "direct"):
        r = worst_case(Fake(), {"mass": (1.5, 1.5)}, performance="error_after_transient", method=method)
        assert r.worst == {"mass": 1.5} and r.episodes == 1
