"""Descriptor designs as ``DesignResult`` (design files, PDC policies): the methods
``descriptor-hinf-tracking`` and ``plf-descriptor-hinf-tracking`` of ``scripts/design.py``.

The PDC law (5.6)/(5.28) u = sum_i sum_k mu_i mu^e_k (K1_ik e + K2_ik x_r) is an ordinary
tracking PDC law (``law="tracking_e"``) on the plant with the product rules (i, k)
(``DescriptorModel.product_plant``; memberships mu_i mu^e_k); when the gains depend on the rule
only (pairing "same", mu^e = mu, or r_e = 1) on the plant itself.  The design file's model is
that TS model (the policy needs no E); the descriptor model is kept in ``extras``.
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.descriptor import DescriptorModel

from ..result import DesignResult
from .ilmi import descriptor_ilmi
from .nominal import DescriptorDesign, descriptor_hinf_tracking
from .uncertain import descriptor_robust_fixed

__all__ = ["descriptor_design_result", "descriptor_hinf_tracking_method", "plf_descriptor_hinf_tracking"]


def _gains(model: DescriptorModel, K1, K2, pairing: str | None):
    r, re = model.n_rules, model.n_e_rules
    if pairing == "same" or re == 1:
        idx = np.arange(r)
        k = idx if pairing == "same" else np.zeros(r, int)
        return model.plant, {"K1": K1[idx, k], "K2": K2[idx, k]}
    plant = model.product_plant(force=True)
    m, n = K1.shape[2:]
    return plant, {"K1": K1.reshape(r * re, m, n), "K2": K2.reshape(r * re, m, n)}


def descriptor_design_result(design: DescriptorDesign, method: str, *, info=None, report=None, lyapunov=None,
                             rho2=None, extras=None, theorem=None) -> DesignResult:
    """A DescriptorDesign (or its gains with a PLF certificate: ``info``, ``report``,
    ``lyapunov``, ``rho2``) as a DesignResult on the (product-rule) plant."""
    model = design.model
    plant, gains = _gains(model, design.K1, design.K2, design.params.get("pairing"))
    lyap = dict(lyapunov) if lyapunov is not None else {k: np.asarray(v) for k, v in design.X.items()}
    ex = {"descriptor_model": model.to_dict(), "K1_ik": design.K1, "K2_ik": design.K2,
          "gain_rules": "plant rules" if plant is model.plant else "product rules (i, k), index i * r_e + k"}
    ex.update({k: v for k, v in design.extras.items() if k in ("sample_check", "n_lmis")})
    ex.update(extras or {})
    rv = design.rho2 if rho2 is None else rho2
    return DesignResult(theorem=theorem or design.theorem, method=method, law="tracking_e", gains=gains,
                        lyapunov=lyap, bound={"kind": "rho2", "value": float(rv),
                                              "minimized": design.params.get("rho2") is None},
                        params={k: v for k, v in design.params.items()}, info=info or design.info,
                        report=report or design.report, model=plant, extras=ex)


def descriptor_hinf_tracking_method(model: DescriptorModel, Ar, Q, *, Dr=None, rho2: float | None = None, dE=None,
                                    robust: bool | None = None, pairing: str | None = None,
                                    common_B: bool | None = None, solver: str = "auto",
                                    margin: float = 1e-6) -> DesignResult:
    """``descriptor-hinf-tracking``: Thm 5.1/5.2 for a model without parametric uncertainty (or
    ``robust=False``), else the fixed-LF Thm 5.3-5.6 on the whole parameter box."""
    if not isinstance(model, DescriptorModel):
        raise ValueError("descriptor-hinf-tracking needs a descriptor model (models.descriptor.DESCRIPTOR_MODELS "
                         "or a tsfuzzy-descriptor/1 file)")
    uncertain = model.plant.parametric is not None
    if robust and not uncertain:
        raise ValueError(f"robust=True needs parametric uncertainty; model {model.name!r} has none")
    if uncertain and robust is not False:
        d = descriptor_robust_fixed(model, Ar, Q, Dr=Dr, dE=dE, rho2=rho2, pairing=pairing, common_B=common_B,
                                    solver=solver, margin=margin)
    else:
        d = descriptor_hinf_tracking(model, Ar, Q, Dr=Dr, rho2=rho2, common_B=common_B, solver=solver, margin=margin)
        d.params["pairing"] = "all"
    return descriptor_design_result(d, "descriptor-hinf-tracking")


def plf_descriptor_hinf_tracking(model: DescriptorModel, Ar, Q, *, Dr=None, rho2: float | None = None, dE=None,
                                 sigma: float = 0.05, fixed_rho2: float | None = None, pairing: str | None = None,
                                 common_B: bool | None = None, solver: str = "auto",
                                 max_iter: int | None = None) -> DesignResult:
    """``plf-descriptor-hinf-tracking``: Algorithm 5.1 (fixed-LF gains by Thm 5.3-5.6 on the shrunk
    box, then Thm 5.7/5.8 on the full box); the certificate is the PLF analysis (X0, X_l)."""
    if not isinstance(model, DescriptorModel):
        raise ValueError("plf-descriptor-hinf-tracking needs a descriptor model (models.descriptor.DESCRIPTOR_MODELS "
                         "or a tsfuzzy-descriptor/1 file)")
    out = descriptor_ilmi(model, Ar, Q, Dr=Dr, dE=dE, rho2=rho2, sigma=sigma, fixed_rho2=fixed_rho2, pairing=pairing,
                          common_B=common_B, solver=solver, max_iter=max_iter)
    an, fixed = out["analysis"], out["design"]
    lyap = {f"{k}_0": v for k, v in an["X0"].items()}
    for l, Xl in enumerate(an["Xl"]):
        lyap.update({f"{k}_{l + 1}": v for k, v in Xl.items()})
    extras = {"ilmi": out["history"], "sample_check": an["sample_check"], "fixed_lf_theorem": fixed.theorem,
              "fixed_lf_rho2": fixed.rho2, "fixed_lf_report": fixed.report.summary(), "n_lmis": an["n_lmis"]}
    fixed.params.update({"sigma": sigma, "rho2": rho2, "fixed_rho2": fixed_rho2})
    return descriptor_design_result(fixed, "plf-descriptor-hinf-tracking", info=an["info"], report=an["report"],
                                    lyapunov=lyap, rho2=an["rho2"], extras=extras,
                                    theorem=f"{an['theorem']} with {out['theorem']}")


# ------------------------------------------------------------------ design records (lmi.registry)
from ..registry import Theorem, register  # noqa: E402


def _descriptor_call(fn, plf: bool):
    def call(inp):
        n = inp.model.n_states
        kw = {"solver": inp.get("solver"), **inp.kwargs("rho2")}
        if plf:
            kw["sigma"] = inp.get("sigma")
            if inp.get("robust") is False:
                raise ValueError("plf-descriptor-hinf-tracking is the robust PLF design; --nominal does not apply")
        elif inp.get("robust") is not None:
            kw["robust"] = inp.get("robust")
        return fn(inp.model, inp.reference.A_r, np.eye(n) if inp.get("Q") is None else inp.get("Q"),
                  Dr=inp.reference.input_matrix(), **kw)
    return call


register(Theorem(
    method="descriptor-hinf-tracking", function=descriptor_hinf_tracking_method, bound="rho2", law="tracking_e",
    cite="thesis Thm 5.1/5.2 (nominal), Thm 5.3-5.6 (uncertain, fixed LF)",
    summary="H-infinity tracking on a descriptor MODEL (descriptor_1dof, two_link_descriptor_9rule, file)",
    flags=("Q", "rho2", "robust", "solver"), needs=("reference",), model="descriptor",
    call=_descriptor_call(descriptor_hinf_tracking_method, False)))
register(Theorem(
    method="plf-descriptor-hinf-tracking", function=plf_descriptor_hinf_tracking, bound="rho2", law="tracking_e",
    cite="thesis Thm 5.7/5.8 with Algorithm 5.1", summary="PLF H-infinity tracking on a descriptor MODEL (--rho2, --sigma)",
    flags=("Q", "rho2", "sigma", "robust", "solver"), needs=("reference",), model="descriptor",
    call=_descriptor_call(plf_descriptor_hinf_tracking, True)))
