"""Relaxations of the double-sum condition  sum_i sum_j mu_i mu_j Phi_ij < 0.

Every synthesis theorem of the thesis ends in such a parameterized LMI; the relaxation that
turns it into finitely many LMIs is selectable per design:

* ``"tanaka_wang"`` -- Phi_ii < 0 and Phi_ij + Phi_ji < 0 for i < j (Tanaka & Wang 2001,
  the basic PDC conditions; seed 003 eq. (19)-(20)).
* ``"tuan"`` -- thesis Lemma A.1 (eq. A.2-A.3, from Tuan et al. 2001): Phi_ii < 0 and
  Phi_ii/(r - 1) + (Phi_ij + Phi_ji)/2 < 0 for 1 <= i != j <= r.  This is what the thesis
  uses in eq. (3.24)-(3.25), (3.45)-(3.46), (4.5)-(4.6), (4.34)-(4.35), (4.55)-(4.56).
* ``"liu_zhang"`` -- slack matrices (Liu & Zhang 2003): Phi_ii < X_ii,
  Phi_ij + Phi_ji <= X_ij + X_ij^T (i < j) and [X_ij] < 0 with X_ji = X_ij^T.
* ``"tuan_coactive"`` -- Lemma A.1 applied at each state to the rules active there: Phi_ii < 0
  and Phi_ii/(c - 1) + (Phi_ij + Phi_ji)/2 < 0 only for rules i != j that can fire together,
  c = the largest number of rules that can fire together (the largest clique of ``pairs``;
  4 for a 3 x 3 grid of triangular sets).  At a state with active set S (|S| <= c, every pair
  of S co-active) Lemma A.1 for the |S| rules of S needs Phi_ii/(|S| - 1) + ... < 0, which
  this implies as Phi_ii < 0.  A different, less conservative theorem than "tuan" (which the
  thesis states for all r rules), so a named choice, never the default.
* ``"all_pairs"`` -- Phi_ij < 0 for every ordered pair: needed when the two sums use different
  membership values, e.g. mu_i(t) mu_j(t - tau) in the input-delay system of seed 003 eq. (8),
  where the symmetric pairing of the other relaxations is not justified.

``pairs`` restricts the pair conditions of "tanaka_wang" and "liu_zhang" to rules that can fire
together (``RuleBase.coactive_pairs``): for the others mu_i mu_j = 0 identically, so dropping
their conditions is exact (for Liu-Zhang their slack X_ij stays free in [X_ij] < 0, which the
same argument allows).  "tuan" always uses every ordered pair, as Lemma A.1 is stated for r rules,
and "all_pairs" every pair by definition.

Norm-bounded uncertainty: a theorem whose phi(i, j) carries S-procedure rows returns it as a
``blocks.UncertainPhi``.  By default (``uncertainty_pairs="sound"``) a pair condition stacks the
rows of its terms, each over its own -c eps I block, so each term mu_i mu_j M_i Delta_i N_ij keeps its
own bound eps M_i M_i^T + N_ij^T N_ij / eps and the relaxation lemma applies to the Schur
complements; rows of a term that is the same in every rule are summed (exact, see
``UncertainPhi``).  ``uncertainty_pairs="thesis"`` sums the whole matrices entry-wise as the
thesis prints eq. (2.46), (3.45)-(3.46), (4.5)-(4.6), (4.34)-(4.35), (4.55)-(4.56): the rows of
(i, j) and (j, i) then share one block row, which is not sufficient for rule-dependent
uncertainty (tests/controllers/test_robust_pair_soundness.py); kept to reproduce printed numbers.

Each relaxation adds its LMIs to an ``LMIProblem`` with family names that cite the theorem's
equations (``eq_ii``, ``eq_ij``).  The pair conditions are added ``lazy``: the engine's active
set imposes them only once a solution violates them (the final point satisfies all of them).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .blocks import UncertainPhi
from .core import Affine, LMIProblem

__all__ = ["RELAXATIONS", "UNCERTAINTY_PAIRS", "add_double_sum", "max_coactive"]

RELAXATIONS = ("tanaka_wang", "tuan", "tuan_coactive", "liu_zhang", "all_pairs")
UNCERTAINTY_PAIRS = ("sound", "thesis")


def max_coactive(r: int, pairs) -> int:
    """Largest number of rules that can fire together: the largest clique of the graph with
    edges ``pairs`` (Bron-Kerbosch with pivoting; r is small)."""
    if pairs is None:
        return r
    nb = {i: set() for i in range(r)}
    for i, j in pairs:
        nb[i].add(j)
        nb[j].add(i)
    best = 1 if r else 0

    def bk(R, P, X):
        nonlocal best
        if not P and not X:
            best = max(best, len(R))
            return
        if len(R) + len(P) <= best:
            return
        u = max(P | X, key=lambda v: len(nb[v] & P))
        for v in list(P - nb[u]):
            bk(R | {v}, P & nb[v], X & nb[v])
            P = P - {v}
            X = X | {v}

    bk(set(), set(range(r)), set())
    return best


def add_double_sum(prob: LMIProblem, r: int, phi: Callable[[int, int], Affine], *,
                   relaxation: str = "tuan", eq_ii: str = "phi_ii", eq_ij: str = "phi_ij",
                   pairs=None, uncertainty_pairs: str = "sound") -> None:
    """Add finitely many LMIs implying sum_ij mu_i mu_j phi(i, j) < 0 (rules 0-based here).

    ``pairs``: set of (i, j), i < j, of rules that can be active together (default: all).
    ``phi`` returns an affine matrix, or a ``blocks.UncertainPhi`` (norm-bounded uncertainty); for
    the latter ``uncertainty_pairs`` is "sound" (rows stacked per term, default) or "thesis" (the
    printed entry-wise sum, not sufficient for rule-dependent uncertainty; see the module docstring).
    Over 80 lines on purpose: one dispatch over the relaxations, each a few lines that read as its
    conditions; split apart they would no longer sit side by side.
    """
    if relaxation not in RELAXATIONS:
        raise ValueError(f"unknown relaxation {relaxation!r}; choose one of {RELAXATIONS}")
    if uncertainty_pairs not in UNCERTAINTY_PAIRS:
        raise ValueError(f"uncertainty_pairs must be one of {UNCERTAINTY_PAIRS}, got {uncertainty_pairs!r}")
    if r < 1:
        raise ValueError(f"need at least one rule, got r={r}")
    cache: dict[tuple[int, int], Affine] = {}

    def P(i, j):
        if (i, j) not in cache:
            v = phi(i, j)
            if isinstance(v, UncertainPhi) and uncertainty_pairs == "thesis":
                v = v.matrix()
            cache[(i, j)] = v
        return cache[(i, j)]

    if isinstance(P(0, 0), UncertainPhi):
        _add_double_sum_uncertain(prob, r, P, relaxation, eq_ii, eq_ij, pairs)
        return

    if relaxation == "all_pairs":
        for i in range(r):
            for j in range(r):
                prob.lmi(f"{eq_ij} (all pairs)", f"i={i + 1},j={j + 1}", P(i, j), sense="<", lazy=i != j)
        return
    if relaxation != "liu_zhang":
        for i in range(r):
            prob.lmi(eq_ii, f"i={i + 1}", P(i, i), sense="<")
    if r == 1:
        if relaxation == "liu_zhang":
            prob.lmi(eq_ii, "i=1", P(0, 0), sense="<")
        return
    def active(i, j):
        return pairs is None or (i, j) in pairs

    if relaxation == "tanaka_wang":
        for i in range(r):
            for j in range(i + 1, r):
                if not active(i, j):
                    continue
                prob.lmi(f"{eq_ij} (Tanaka-Wang)", f"i={i + 1},j={j + 1}", P(i, j) + P(j, i), sense="<",
                         lazy=True)
    elif relaxation == "tuan":
        for i in range(r):
            for j in range(r):
                if i != j:
                    prob.lmi(eq_ij, f"i={i + 1},j={j + 1}",
                             P(i, i) / (r - 1) + 0.5 * (P(i, j) + P(j, i)), sense="<", lazy=True)
    elif relaxation == "tuan_coactive":
        c = max_coactive(r, pairs)
        for i in range(r):
            for j in range(r):
                if i != j and c > 1 and active(min(i, j), max(i, j)):
                    prob.lmi(f"{eq_ij} (Lemma A.1 on co-active rules, c={c})", f"i={i + 1},j={j + 1}",
                             P(i, i) / (c - 1) + 0.5 * (P(i, j) + P(j, i)), sense="<", lazy=True)
    else:  # liu_zhang
        k = P(0, 0).shape[0]
        group = f"liu_zhang {eq_ii}"
        X = {}
        for i in range(r):
            X[(i, i)] = prob.sym(f"slack_X{i + 1}{i + 1}", k)
            for j in range(i + 1, r):
                X[(i, j)] = prob.var(f"slack_X{i + 1}{j + 1}", (k, k))
        for i in range(r):
            prob.lmi(f"{eq_ii} (Liu-Zhang)", f"i={i + 1}", P(i, i) - X[(i, i)], sense="<", group=group)
            for j in range(i + 1, r):
                if not active(i, j):
                    continue
                prob.lmi(f"{eq_ij} (Liu-Zhang)", f"i={i + 1},j={j + 1}",
                         P(i, j) + P(j, i) - X[(i, j)] - X[(i, j)].T, sense="<=", lazy=True, group=group)
        big = [[X[(i, j)] if j == i else X[(j, i)].T for j in range(i + 1)] for i in range(r)]
        prob.lmi("Liu-Zhang slack [X_ij] < 0", "all", big, sense="<", group=group)
        _liu_zhang_completion(prob, r, P, X, k, group, eq_ii, eq_ij, active)


def _add_double_sum_uncertain(prob, r, P, relaxation, eq_ii, eq_ij, pairs):
    """``add_double_sum`` for ``UncertainPhi`` terms: the same conditions, with each term's
    S-procedure rows kept apart (``UncertainPhi.combine``).  A single term phi_ii < 0 is its whole
    matrix (its rows are its own)."""
    comb = UncertainPhi.combine

    def active(i, j):
        return pairs is None or (i, j) in pairs

    if relaxation == "all_pairs":
        for i in range(r):
            for j in range(r):
                prob.lmi(f"{eq_ij} (all pairs)", f"i={i + 1},j={j + 1}", P(i, j).matrix(), sense="<", lazy=i != j)
        return
    if relaxation != "liu_zhang":
        for i in range(r):
            prob.lmi(eq_ii, f"i={i + 1}", P(i, i).matrix(), sense="<")
    if r == 1:
        if relaxation == "liu_zhang":
            prob.lmi(eq_ii, "i=1", P(0, 0).matrix(), sense="<")
        return
    if relaxation == "tanaka_wang":
        for i in range(r):
            for j in range(i + 1, r):
                if active(i, j):
                    prob.lmi(f"{eq_ij} (Tanaka-Wang)", f"i={i + 1},j={j + 1}",
                             comb([(1.0, P(i, j)), (1.0, P(j, i))]), sense="<", lazy=True)
    elif relaxation in ("tuan", "tuan_coactive"):
        c = r if relaxation == "tuan" else max_coactive(r, pairs)
        fam = eq_ij if relaxation == "tuan" else f"{eq_ij} (Lemma A.1 on co-active rules, c={c})"
        for i in range(r):
            for j in range(r):
                if i == j or c < 2 or (relaxation == "tuan_coactive" and not active(min(i, j), max(i, j))):
                    continue
                prob.lmi(fam, f"i={i + 1},j={j + 1}",
                         comb([(1.0 / (c - 1), P(i, i)), (0.5, P(i, j)), (0.5, P(j, i))]), sense="<", lazy=True)
    else:  # liu_zhang: slacks on the head (the G_ij of the lemma are the Schur complements on the rows)
        k = P(0, 0).head_size
        group = f"liu_zhang {eq_ii}"
        X = {}
        for i in range(r):
            X[(i, i)] = prob.sym(f"slack_X{i + 1}{i + 1}", k)
            for j in range(i + 1, r):
                X[(i, j)] = prob.var(f"slack_X{i + 1}{j + 1}", (k, k))
        for i in range(r):
            prob.lmi(f"{eq_ii} (Liu-Zhang)", f"i={i + 1}", comb([(1.0, P(i, i))], extra=-X[(i, i)]), sense="<",
                     group=group)
            for j in range(i + 1, r):
                if active(i, j):
                    prob.lmi(f"{eq_ij} (Liu-Zhang)", f"i={i + 1},j={j + 1}",
                             comb([(1.0, P(i, j)), (1.0, P(j, i))], extra=-X[(i, j)] - X[(i, j)].T), sense="<=",
                             lazy=True, group=group)
        big = [[X[(i, j)] if j == i else X[(j, i)].T for j in range(i + 1)] for i in range(r)]
        prob.lmi("Liu-Zhang slack [X_ij] < 0", "all", big, sense="<", group=group)
        delta = prob.margin * prob.scale
        for i in range(r):
            prob.lmi(f"{eq_ii} (Liu-Zhang completion: Phi_ii < -2 delta I)", f"i={i + 1}",
                     P(i, i).matrix() + delta * np.eye(P(i, i).matrix().shape[0]), sense="<", group=group,
                     shadow=True)
            for j in range(i + 1, r):
                if active(i, j):
                    prob.lmi(f"{eq_ij} (Liu-Zhang completion: Tanaka-Wang pair)", f"i={i + 1},j={j + 1}",
                             comb([(1.0, P(i, j)), (1.0, P(j, i))]), sense="<", lazy=True, group=group, shadow=True)

        def complete():
            vals = {}
            for i in range(r):
                vals[f"slack_X{i + 1}{i + 1}"] = P(i, i).completion_slack(delta)
                for j in range(i + 1, r):
                    vals[f"slack_X{i + 1}{j + 1}"] = np.zeros((k, k))
            return vals

        prob.add_completion(group, complete, [f"slack_X{i + 1}{j + 1}" for i in range(r) for j in range(i, r)])


def _liu_zhang_completion(prob, r, P, X, k, group, eq_ii, eq_ij, active):
    """Short cut for the Liu-Zhang slacks (``LMIProblem.add_completion``): solve with
    Phi_ii < -2 delta I (implied by Phi_ii < X_ii - delta I and X_ii < -delta I, so the first
    active-set round is a lower bound) and the Tanaka-Wang pairs Phi_ij + Phi_ji < 0 (lazy), then
    X_ii = Phi_ii + delta I and X_ij = 0 satisfy every Liu-Zhang LMI: Phi_ii - X_ii = -delta I,
    Phi_ij + Phi_ji - 0 <= 0, [X_ij] = diag(X_ii) <= -delta I.  When the lower bound meets the
    objective this is the Liu-Zhang optimum; otherwise the engine solves the whole problem."""
    delta = prob.margin * prob.scale
    I = np.eye(k)
    for i in range(r):
        prob.lmi(f"{eq_ii} (Liu-Zhang completion: Phi_ii < -2 delta I)", f"i={i + 1}", P(i, i) + delta * I,
                 sense="<", group=group, shadow=True)
        for j in range(i + 1, r):
            if active(i, j):
                prob.lmi(f"{eq_ij} (Liu-Zhang completion: Tanaka-Wang pair)", f"i={i + 1},j={j + 1}",
                         P(i, j) + P(j, i), sense="<", lazy=True, group=group, shadow=True)

    def complete():
        vals = {}
        for i in range(r):
            Pii = P(i, i).value
            vals[f"slack_X{i + 1}{i + 1}"] = 0.5 * (Pii + Pii.T) + delta * I
            for j in range(i + 1, r):
                vals[f"slack_X{i + 1}{j + 1}"] = np.zeros((k, k))
        return vals

    names = [f"slack_X{i + 1}{j + 1}" for i in range(r) for j in range(i, r)]
    prob.add_completion(group, complete, names)
