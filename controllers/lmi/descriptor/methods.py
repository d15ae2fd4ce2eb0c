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
    ``robust=False``), else the fixed-LF Thm 5.3-5.6 on the whole parameter box.

    For the fuzzy descriptor system (5.2) sum_k mu^e_k E_k x' = sum_i mu_i (A_i x + B_i u + D_i w),
    the reference model x_r' = A_r x_r + D_r r (5.3) and the law (5.6)
    u = sum_i sum_k mu_i mu^e_k (K1_ik e + K2_ik x_r), e = x - x_r (5.4): Theorem 5.1
    (eq. 5.8-5.10; Theorem 5.2, eq. 5.22, when every B_i is equal) certifies
    ``int e'Qe dt <= rho^2 int (w'w + r'r) dt`` from zero initial state (5.5).  With parametric
    uncertainty (5.25)-(5.27) Theorems 5.3-5.6 (fixed Lyapunov function, every vertex of the
    parameter box) do the same robustly.

    Parameters
    ----------
    model : DescriptorModel
        The descriptor model (``models.descriptor``): plant rules (A_i, B_i, D_i), E-rules E_k and,
        for the robust theorems, the plant's parametric uncertainty and ``E_param``.
    Ar : array_like
        The reference-model matrix A_r (n, n) of (5.3), Hurwitz.
    Q : float or array_like
        The tracking-error weight of (5.5), n x n positive definite (scalar: a multiple of I).
    Dr : array_like, optional
        D_r (n, n_r): the channels of r in (5.3) (default I_n).
    rho2 : float, optional
        A given level rho^2 > 0, or None (default) to minimize it.
    dE : NormBounded, optional
        Norm-bounded uncertainty of E over the E-rules (terms M (r_e, n, p), N1 (r_e, p, n)); robust
        theorems only.
    robust : bool, optional
        None (default): Theorems 5.3-5.6 when the plant has parametric uncertainty, else 5.1/5.2;
        False: the nominal theorem; True: require parametric uncertainty.
    pairing : {"same", "all"}, optional
        Robust theorems: "same" (mu^e = mu, Theorems 5.5/5.6; default when the E premises are the
        plant's) or "all" (every (i, k) pair, Theorems 5.3/5.4).
    common_B : bool, optional
        Use the common-B theorem (5.2, 5.4, 5.6); default: when all B_i (and dB = 0) allow it.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    margin : float, optional
        Relative strictness margin of the strict LMIs.

    Returns
    -------
    DesignResult
        ``method="descriptor-hinf-tracking"``, law ``"tracking_e"`` on the plant (the design's
        ``model``; the product-rule plant (i, k), index i r_e + k, unless the gains depend on the
        rule only): ``gains["K1"]``, ``gains["K2"]`` (rules, m, n); ``lyapunov`` holds the blocks
        ``"X11"``, ``"X21"``, ``"X22"``, ``"X31"``, ``"X32"``, ``"X33"`` (n, n) of the theorem's X;
        ``bound`` of kind ``"rho2"``: ``value`` and ``minimized``; ``extras`` keep the descriptor
        model, the gains K1_ik, K2_ik and ``gain_rules`` (and ``sample_check`` for the robust
        theorems).

    Raises
    ------
    InfeasibleDesign
        No design reaches the given ``rho2`` (with the checked Farkas certificate).
    NotVerified
        The returned point fails the numpy check and no infeasibility certificate passed.
    ValueError
        Not a DescriptorModel, ``robust=True`` without parametric uncertainty, a plant without
        D_i, an E(x) singular on the domain, A_r not Hurwitz, a bad Q or D_r, a non-positive
        ``rho2``, or ``common_B=True`` with different B_i.

    Examples
    --------
    Example (5.23)/(5.24) of Sec. 5.3.3 (two plant rules, two E-rules):

    >>> import numpy as np
    >>> from tsfuzzy.controllers.lmi import descriptor_hinf_tracking_method
    >>> from tsfuzzy.models.descriptor import descriptor_1dof
    >>> Ar, Dr = np.array([[0.0, 1.0], [-2.0, -3.0]]), np.array([[0.0], [1.0]])
    >>> d = descriptor_hinf_tracking_method(descriptor_1dof(), Ar, 0.1, Dr=Dr, rho2=0.05)
    >>> d.verified, d.theorem, d.law, d.bound["value"]
    (True, 'Theorem 5.2 (eq. 5.22)', 'tracking_e', 0.05)
    >>> d.gains["K1"].shape, d.extras["gain_rules"]
    ((4, 1, 2), 'product rules (i, k), index i * r_e + k')
    """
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
    box, then Thm 5.7/5.8 on the full box); the certificate is the PLF analysis (X0, X_l).

    Robust H-infinity tracking of the uncertain fuzzy descriptor system (5.25)-(5.27) with a
    parameter-dependent X(theta) = X0 + sum_l theta_l X_l: for c = 0, 1, ... the fixed-LF gains of
    Theorems 5.3-5.6 on the parameter box scaled by 1 - c sigma, then the conditions of Theorem 5.7
    (eq. 5.58-5.62), or 5.8 (eq. 5.77-5.79: common B and mu^e = mu), with those gains on the full box,
    certifying
    ``int e'Qe dt <= rho^2 int (w'w + r'r) dt`` (5.5); the first factor that passes ends the run.

    Parameters
    ----------
    model : DescriptorModel
        The descriptor model with parametric uncertainty on the plant (and optionally ``E_param``).
    Ar : array_like
        The reference-model matrix A_r (n, n) of (5.3), Hurwitz.
    Q : float or array_like
        The tracking-error weight of (5.5), n x n positive definite.
    Dr : array_like, optional
        D_r (n, n_r) of (5.3) (default I_n).
    rho2 : float, optional
        The level rho^2 > 0 of both steps; None (default) minimizes it in both (the PLF minimum with
        the gains of the first factor that passes).
    dE : NormBounded, optional
        Norm-bounded uncertainty of E over the E-rules.
    sigma : float, optional
        The shrink step of Algorithm 5.1, in (0, 1) (default 0.05).
    fixed_rho2 : float, optional
        The level of the fixed-LF step when it should differ from ``rho2``.
    pairing : {"same", "all"}, optional
        "same" (mu^e = mu; default when the E premises are the plant's) or "all".
    common_B : bool, optional
        Use the common-B theorems (5.4, 5.6, 5.8); default: when they apply.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route of both steps.
    max_iter : int, optional
        At most this many factors (default: all while 1 - c sigma > 0).

    Returns
    -------
    DesignResult
        ``method="plf-descriptor-hinf-tracking"``, law ``"tracking_e"``: ``gains["K1"]``,
        ``gains["K2"]`` (rules, m, n) of the fixed-LF design that passed; ``lyapunov`` holds
        ``"X11_0"`` ... ``"X33_0"`` (X0) and ``"X11_l"`` ... ``"X33_l"`` (X_l, l = 1..L), each
        (n, n); ``bound`` of kind ``"rho2"`` (the PLF level); ``info`` and the verification
        ``report`` are the PLF analysis's; ``extras`` hold ``ilmi`` (the history),
        ``sample_check``, ``fixed_lf_theorem``, ``fixed_lf_rho2`` and ``fixed_lf_report``.

    Raises
    ------
    ILMIFailed
        No factor gives gains that pass the PLF conditions (or ``max_iter`` reached); carries the
        history.
    ValueError
        Not a DescriptorModel, a model without parametric uncertainty, ``sigma`` outside (0, 1), a
        non-positive ``rho2``, a bad ``max_iter``, Q or D_r, or A_r not Hurwitz.

    Examples
    --------
    The test-scale uncertain descriptor model built on example (5.23) (one parameter):

    >>> import numpy as np
    >>> from tsfuzzy.controllers.lmi import plf_descriptor_hinf_tracking
    >>> from tsfuzzy.models.descriptor import descriptor_1dof_uncertain
    >>> m = descriptor_1dof_uncertain(general_B=False, same_premises=True, dB=0.0, input_theta=False)
    >>> Ar, Dr = np.array([[0.0, 1.0], [-2.0, -3.0]]), np.array([[0.0], [1.0]])
    >>> d = plf_descriptor_hinf_tracking(m, Ar, 0.1, Dr=Dr, rho2=0.02)
    >>> d.verified, d.extras["sample_check"]["passed"], d.bound["value"]
    (True, True, 0.02)
    >>> d.theorem
    'Theorem 5.8 (eq. 5.77-5.79) with Algorithm 5.1 (Theorem 5.6 -> Theorem 5.8)'
    """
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
    cite="thesis Thm 5.7/5.8 with Algorithm 5.1",
    summary="PLF H-infinity tracking on a descriptor MODEL (--rho2, --sigma)",
    flags=("Q", "rho2", "sigma", "robust", "solver"), needs=("reference",), model="descriptor",
    call=_descriptor_call(plf_descriptor_hinf_tracking, True)))
