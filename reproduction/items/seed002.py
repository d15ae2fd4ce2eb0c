"""Seed 002 (Chang & Chen 2010): the Hodgkin-Huxley fibre's fuzzy-spatial model (Sec. V) and the
attenuation level rho0 (scripts/seed002_nerve.py runs the design and the env)."""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.printed.seed002 import PRINTED

from .core import Result, item

SEED = PRINTED         # A1, A2, sigma, rho0, ratio as printed (models.printed.seed002)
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
                  "reading A, rho0 = 0.0440 (as printed, 'rho0 = 0.0440'): ours is a gain-independent lower bound on "
                  "any rho satisfying (27), hence (36)-(37) (R1 = R2 = 1; the seed prints neither): 0.0440 would need "
                  f"R1 <= {SEED['rho0'] / b:.3f}, and the printed simulated ratio 0.01712 would exceed rho0^2 = "
                  f"0.001936 by 8.8x.  Reading B (item 002-rho0-squared) removes both conflicts; Theorem 5 itself "
                  f"gives rho = 44.5 at N = 10",
                  shown_by=f"{REF}::test_rho0_0440_is_below_a_gain_independent_lower_bound_of_27")


@item("002-rho0-squared", "seed 002 Sec. V", "HH cable, reading B: (37) minimizes rho^2, so the printed 0.0440 is "
      "rho0^2 (rho0 = 0.2098): the gain-independent lower bound on rho against 0.2098", quick=True)
def _s002_rho0_sq(ctx):
    from tsfuzzy.controllers.lmi.spatial_tracking import tracking_lower_bound

    b = tracking_lower_bound(_printed(10), weight="dx", omegas=np.array([0.0, 0.1, 1.0, 10.0, 100.0]))["bound"]
    rho0 = float(np.sqrt(SEED["rho0"]))
    return Result(f"rho0 = sqrt(0.0440) = {rho0:.4f} is achievable", b, ("below", rho0),
                  f"reading B: the constrained optimization (37) is over rho^2, and the printed 'rho0 = 0.0440' is its "
                  f"value: rho0 = {rho0:.4f}.  Then the gain-independent lower bound {b:.4f} (R1 = R2 = 1, weight dx) "
                  f"is met, and the printed simulated ratio 0.01712 < 0.0440 = rho0^2 holds (the text's '0.01712 < "
                  f"rho0^2 = 0.0440^2' is false as printed: 0.0440^2 = 0.001936).  The project settles on reading B",
                  details={"rho0": rho0, "lower_bound": b, "ratio_printed": SEED["ratio"]})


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
                  f"at {y_star:.3f} mV, not an operating point of the seed", details={"y_star_mV": y_star},
                  shown_by=f"{REF}::test_local_model_A1_reproduced_A2_and_sigma_inconsistent_with_printed_f")


@item("002-sigma", "seed 002 Sec. V", "HH cable: approximation bound sigma of the printed A1, A2 (Theorem 1)",
      quick=True)
def _s002_sigma(ctx):
    from tsfuzzy.models.plants.nerve_hh import approximation_bound
    b = approximation_bound([SEED["A1"], SEED["A2"]])
    return Result(SEED["sigma"], float(b["sigma"]), ("rel", 0.05),
                  f"cannot follow from the printed f: with the printed A1, A2 no membership in [0, 1] brings the "
                  f"fuzzy model within {b['sigma']:.2f} |y| of f at y = {b['argmax_y']:g} mV",
                  details={"argmax_y": float(b["argmax_y"])},
                  shown_by=f"{REF}::test_local_model_A1_reproduced_A2_and_sigma_inconsistent_with_printed_f")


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


@item("002-fig3", "seed 002 Fig. 3", "HH cable closed loop on TSFuzzy/NerveHH-v0 (N = 10, n(t) = d(t) = sin t, "
      "reference (40), 30 ms) under our observer-based design: int ||R ybar||^2 / int ||v||^2 (several minutes)")
def _s002_fig3(ctx):
    import json

    from .. import seed002_nerve

    out = ctx.out / "seed002_fig3"
    if seed002_nerve.main(["--out", str(out)]) != 0:
        raise RuntimeError("scripts/seed002_nerve.py failed")
    m = json.loads((out / "metrics.json").read_text())
    ratio2 = float(m["ratio"]) ** 2
    return Result(SEED["ratio"], ratio2, ("rel", 0.05),
                  f"the printed set-up (grid dx = 1/9, N = 10; sensors at 0.2..0.8 with n(t) = sin t on sensors 2 and "
                  f"4; d(t) = sin t at 0.5; y(x, 0) = 0; reference (40)) with our observer-based design on the printed "
                  f"model: certified rho = {m['rho']:.3f} (rho^2 = {m['rho'] ** 2:.4g}), measured ratio {ratio2:.4g} "
                  f"<= rho^2 (the certificate's own claim, from y(0) = 0), against the printed 0.01712 < 0.0440 = "
                  f"rho0^2 (reading B, item 002-rho0-squared).  Not reproduced: our certified level is "
                  f"{m['rho'] / np.sqrt(SEED['rho0']):.0f}x reading B's rho0, and the seed's Theorem 5 form gives 44.5 "
                  f"(R1, R2 and the design's gains are not printed); Fig. 3 analogue: seed002_fig3/fig3.png",
                  figures=["seed002_fig3/fig3.png"],
                  details={"rho": m["rho"], "ratio_sqrt": m["ratio"], "terminated": m["terminated"],
                           "max_abs_u": m["max_abs_u"]})
