"""The structural pieces of seed 001's Algorithm 1 (``homotopy``): the gain mask of a
partial-state (output) feedback -- which entries of K_i may be non-zero -- the masked gain
variables of an LMI problem, and the numpy check of the closed-loop conditions (eq. 12-13) for
given gains and P (``check_structured``), used after every homotopy step.
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .core import LMICheck, LMIProblem, VerificationReport, he

__all__ = ["structure_mask", "check_structured"]


def _scale(model: TSModel) -> float:
    return float(max(1.0, max(np.linalg.norm(a, 2) for a in model.A)))


# ----------------------------------------------------------------------------- the mask
def structure_mask(model: TSModel, mask=None, *, measured=None) -> np.ndarray:
    """Boolean allowed-entry pattern (r, m, n) of the structured gains.

    ``measured``: indices of the states that may be fed back (seed 001 eq. (12): K_i = [Kbar_i, 0]
    with ``measured = [0, 1]``).  ``mask``: an explicit pattern (m, n) shared by all rules or
    (r, m, n), true/1 = free entry, false/0 = structural zero.  Exactly one of the two.
    """
    r, m, n = model.n_rules, model.n_inputs, model.n_states
    if (mask is None) == (measured is None):
        raise ValueError("give exactly one of mask= (allowed gain entries) or measured= (fed-back states)")
    if measured is not None:
        idx = [int(i) for i in np.atleast_1d(measured)]
        bad = [i for i in idx if not 0 <= i < n]
        if bad:
            raise ValueError(f"measured state indices {bad} are outside 0..{n - 1}")
        if not idx:
            raise ValueError("measured= is empty: no state may be fed back")
        M = np.zeros((r, m, n), dtype=bool)
        M[:, :, idx] = True
    else:
        a = np.asarray(mask)
        if a.shape == (m, n):
            a = np.broadcast_to(a, (r, m, n))
        if a.shape != (r, m, n):
            raise ValueError(f"mask must have shape {(m, n)} or {(r, m, n)}, got {a.shape}")
        if not np.all(np.isin(a, (0, 1, True, False))):
            raise ValueError("mask entries must be 0/1 or booleans (1 = free gain entry)")
        M = a.astype(bool).copy()
    if not M.any():
        raise ValueError("the mask removes every gain entry of every input channel: u = 0 is the only "
                         "structured controller; free at least one entry")
    for i in range(r):
        if not M[i].any():
            raise ValueError(f"the mask removes every input channel of rule {i + 1}: its structured gain "
                             "would be zero")
    return M


def _structured(prob: LMIProblem, mask_i: np.ndarray, name: str):
    """Expression sum_a e_a (v_a S_a) with v_a the free entries of row a (a structured gain)."""
    m, n = mask_i.shape
    terms, var_rows = [], []
    for a in range(m):
        cols = np.flatnonzero(mask_i[a])
        if cols.size == 0:
            var_rows.append(None)
            continue
        v = prob.var(f"{name}_row{a + 1}", (1, cols.size))
        S = np.zeros((cols.size, n))
        S[np.arange(cols.size), cols] = 1.0
        e = np.zeros((m, 1))
        e[a, 0] = 1.0
        terms.append(e @ (v @ S))
        var_rows.append((f"{name}_row{a + 1}", cols))
    return sum(terms[1:], terms[0]), var_rows


def _value(sol, m: int, n: int, rows) -> np.ndarray:
    K = np.zeros((m, n))
    for a, rc in enumerate(rows):
        if rc is not None:
            name, cols = rc
            K[a, cols] = np.asarray(sol[name]).reshape(-1)
    return K


# ------------------------------------------------------------------- numpy conditions
def _conditions(model: TSModel, K: np.ndarray, P: np.ndarray, relaxation: str):
    """[(family, label, F)] of the chosen relaxation for gains K (r, m, n) and a fixed P (numpy)."""
    A, B, r = model.A, model.B, model.n_rules

    def phi(i, j):
        return he(P @ (A[i] + B[i] @ K[j]))

    out = []
    pairs = model.rule_base.coactive_pairs()
    if relaxation == "all_pairs":
        return [("(6)-(7) F_ij < 0 (all pairs)", f"i={i + 1},j={j + 1}", phi(i, j))
                for i in range(r) for j in range(r)]
    for i in range(r):
        out.append(("(6) F_ii < 0", f"i={i + 1}", phi(i, i)))
    if relaxation == "tanaka_wang":
        for i in range(r):
            for j in range(i + 1, r):
                if (i, j) in pairs:
                    out.append(("(7) F_ij < 0", f"i={i + 1},j={j + 1}", phi(i, j) + phi(j, i)))
    elif relaxation == "tuan" and r > 1:
        for i in range(r):
            for j in range(r):
                if i != j:
                    out.append(("(Lemma A.1) pair", f"i={i + 1},j={j + 1}",
                                phi(i, i) / (r - 1) + 0.5 * (phi(i, j) + phi(j, i))))
    elif relaxation == "liu_zhang":
        raise ValueError("the homotopy checks its conditions without slack variables: use relaxation "
                         "'tanaka_wang', 'tuan' or 'all_pairs'")
    return out


def check_structured(model: TSModel, K, P, *, relaxation: str = "tanaka_wang", margin: float = 1e-6,
                     mask=None) -> VerificationReport:
    """Numpy check of (6)-(7) (or the chosen relaxation) for given gains and P, plus P > 0 (strict:
    lambda_max <= -margin * scale * ||P|| / 2).  With ``mask``, a gain on a masked entry is a
    ValueError (the structure (12) is exact by construction, not a margin)."""
    K = np.asarray(K, dtype=float)
    P = 0.5 * (np.asarray(P, dtype=float) + np.asarray(P, dtype=float).T)
    delta = margin * _scale(model) * float(np.linalg.norm(P, 2))
    checks = []
    lamP = float(np.linalg.eigvalsh(-P)[-1])
    checks.append(LMICheck("P > 0", "P", P.shape[0], True, delta, lamP, -0.5 * delta, lamP <= -0.5 * delta))
    for fam, lab, F in _conditions(model, K, P, relaxation):
        lam = float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1])
        checks.append(LMICheck(fam, lab, F.shape[0], True, delta, lam, -0.5 * delta, lam <= -0.5 * delta))
    if mask is not None:
        off = float(np.abs(K[~np.asarray(mask, bool)]).max(initial=0.0))
        if off != 0.0:
            raise ValueError(f"the gains violate the structure (12): max |K| on a masked entry is {off:.3g}")
    return VerificationReport(tuple(checks))
