"""Seed 002 (Chang & Chen 2010): the Hodgkin-Huxley fibre's fuzzy-spatial model (Sec. V) and the
attenuation level rho0 (scripts/seed002_nerve.py runs the design and the env)."""
from __future__ import annotations

import numpy as np

from .core import Result, item

SEED = {"A1": -0.8089, "A2": -2.6473, "sigma": 1.67e-2, "rho0": 0.0440}
REF = "tests/seeds/test_seed002.py"


def _printed(n):
    from tsfuzzy.models.plants.nerve_hh import NerveHHParams, spatial_model
    sm = spatial_model(NerveHHParams(n_grid=n), A_local=[SEED["A1"], SEED["A2"]])   # the printed model
    sm.sigma = SEED["sigma"]
    return sm


@item("002-rho0", "seed 002 Sec. V", "HH cable: attenuation level rho0 against a gain-independent lower bound",
      quick=True)
def _s002_rho0(ctx):
    from tsfuzzy.controllers.lmi.spatial_tracking import tracking_lower_bound

    b = tracking_lower_bound(_printed(10), weight="dx", omegas=np.array([0.0, 0.1, 1.0, 10.0, 100.0]))["bound"]
    return Result(SEED["rho0"], b, ("rel", 0.05),
                  "ours is a lower bound on any rho satisfying (27), hence (36)-(37), for any gains (R1 = R2 = 1; "
                  f"the seed prints neither): 0.0440 would need R1 <= {SEED['rho0'] / b:.3f}; Theorem 5 itself gives "
                  f"rho = 44.5 at N = 10 ({REF})")


@item("002-A1", "seed 002 eq. (12)", "HH cable: local linear model A1", quick=True)
def _s002(ctx):
    from tsfuzzy.models.plants.nerve_hh import secant_models

    return Result(SEED["A1"], float(secant_models()[0]), ("abs", 5e-5), "the secant f(-5)/(-5) of the printed f")


@item("002-A2", "seed 002 eq. (12)", "HH cable: local linear model A2 (secant at the 30 mV operating point)",
      quick=True)
def _s002_a2(ctx):
    from scipy.optimize import brentq

    from tsfuzzy.models.plants.nerve_hh import ionic_current, secant_models
    y_star = brentq(lambda y: ionic_current(y) / y - SEED["A2"], 5.0, 9.9)
    return Result(SEED["A2"], float(secant_models()[1]), ("abs", 5e-5),
                  f"cannot follow from the printed f: the secant at 30 mV is the value here; -2.6473 is the secant "
                  f"at {y_star:.3f} mV, not an operating point of the seed ({REF})", details={"y_star_mV": y_star})


@item("002-sigma", "seed 002 Sec. V", "HH cable: approximation bound sigma of the printed A1, A2 (Theorem 1)",
      quick=True)
def _s002_sigma(ctx):
    from tsfuzzy.models.plants.nerve_hh import approximation_bound
    b = approximation_bound([SEED["A1"], SEED["A2"]])
    return Result(SEED["sigma"], float(b["sigma"]), ("rel", 0.05),
                  f"cannot follow from the printed f: with the printed A1, A2 no membership in [0, 1] brings the "
                  f"fuzzy model within {b['sigma']:.2f} |y| of f at y = {b['argmax_y']:g} mV ({REF})",
                  details={"argmax_y": float(b["argmax_y"])})


@item("002-theorem5", "seed 002 Theorem 5", "Theorem 5 (36)-(37) with Appendix B's printed Xi, printed model, N = 3, "
      "varsigma = 3: rho")
def _s002_thm5(ctx):
    from tsfuzzy.controllers.lmi.spatial_tracking import theorem5_lmi, tracking_lower_bound
    sm = _printed(3)
    d = theorem5_lmi(sm, varsigma=3.0, lemma3="printed")
    lb = tracking_lower_bound(sm)["bound"]
    return Result(SEED["rho0"], float(d["rho"]), ("rel", 0.05),
                  f"on the slow test's grid N = 3 (scripts/seed002_nerve.py --theorem5 10: 44.53 at N = 10) the "
                  f"printed form gives rho = {d['rho']:.2f} (above the gain-independent lower bound {lb:.3g} on this "
                  f"grid; the identity form of Lemma 3 is infeasible for M >= 2); 0.0440 is below the lower bound at "
                  f"N = 10 (item 002-rho0) ({REF})",
                  details={"xi": float(d["xi"]), "xi2": float(d["xi2"]), "lower_bound": lb})
