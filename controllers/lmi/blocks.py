"""Numeric building blocks shared by the theorems: weights, uncertainty rows, gain limits, the
tracking augmentation in error coordinates."""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel
from tsfuzzy.models.validate import weight_matrix

from .core import LMIProblem, assemble, problem_scale

__all__ = ["problem_scale", "psd_sqrt", "weight", "hurwitz", "tracking_augmentation", "gain_limit",
           "uncertainty_terms", "epsilon_vars", "epsilon_names", "with_uncertainty", "UncertainPhi",
           "uncertain_phi", "rule_independent_terms", "gains_from", "output_epsilon_vars", "output_uncertainty_rows",
           "state_channel_epsilon_vars", "state_channel_rows", "refuse_output_channel", "refuse_state_channel",
           "model_terms", "operating_point", "feedforward", "trace_of"]


def weight(name: str, W, size: int) -> np.ndarray:
    """A symmetric positive-definite weight of the given size: a scalar (times I), a length-``size``
    diagonal or a matrix (``models.validate.weight_matrix``, the validator the envs use too)."""
    W = weight_matrix(name, W, size, definite="positive")
    return 0.5 * (W + W.T)


def psd_sqrt(W: np.ndarray) -> np.ndarray:
    """Symmetric square root of a positive-definite matrix (Schur blocks W^(1/2) Y with -I)."""
    lam, V = np.linalg.eigh(W)
    return (V * np.sqrt(lam)) @ V.T


def hurwitz(name: str, A, n: int) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    if A.shape != (n, n):
        raise ValueError(f"{name} must be {n}x{n}, got shape {A.shape}")
    ev = np.linalg.eigvals(A)
    if not np.all(ev.real < 0):
        raise ValueError(f"{name} must be asymptotically stable (Hurwitz); eigenvalues {np.round(ev, 4).tolist()}")
    return A


def tracking_augmentation(model: TSModel, Ar: np.ndarray):
    """Augmented tracking matrices in error coordinates xi = (e, x_r), e = x - x_r.

    From x_bar = (x, x_r) with A_bar_i = diag(A_i, A_r), B_bar_i = [B_i; 0] (eq. 3.12), the
    congruence T = [[I, -I], [0, I]] gives (eq. 4.54)
        A_xi_i = [[A_i, A_i - A_r], [0, A_r]],   B_xi_i = [B_i; 0].
    Returns (A_xi (r, 2n, 2n), B_xi (r, 2n, m), T).
    """
    n, r, m = model.n_states, model.n_rules, model.n_inputs
    I = np.eye(n)
    T = np.block([[I, -I], [np.zeros((n, n)), I]])
    Ax = np.zeros((r, 2 * n, 2 * n))
    Ax[:, :n, :n] = model.A
    Ax[:, :n, n:] = model.A - Ar
    Ax[:, n:, n:] = Ar
    Bx = np.zeros((r, 2 * n, m))
    Bx[:, :n, :] = model.B
    return Ax, Bx, T


def uncertainty_terms(model: TSModel, i: int, n_aug: int = 0, repeat_n1: bool = False):
    """(M, N1, N2) per uncertainty term for rule i, padded to the augmented state if needed.

    For tracking in error coordinates (eq. 4.54): M_bar = [M; 0], N1_bar = [N1, N1]
    (because dA acts on x = e + x_r), N2_bar = N2.  Without norm-bounded data returns [].
    """
    nb = model.norm_bounded
    if nb is None:
        return []
    out = []
    n = model.n_states
    for Ml, N1l, N2l in zip(nb.M, nb.N1, nb.N2):
        M, N1, N2 = Ml[i], N1l[i], N2l[i]
        if n_aug:
            M = np.vstack([M, np.zeros((n_aug - n, M.shape[1]))])
            N1 = np.hstack([N1, N1]) if repeat_n1 else np.hstack([N1, np.zeros((N1.shape[0], n_aug - n))])
        out.append((M, N1, N2))
    return out


def with_uncertainty(rows: list, terms, eps, Y, X) -> list:
    """Add one rule's norm-bounded uncertainty to a lower-triangular block list (in place):
    sum_l eps_l M_l M_l^T to block (0, 0) and the Schur rows [N1_l Y + N2_l X, 0, ..., -eps_l I]
    -- the S-procedure bound of Appendix A (eq. A.14/A.19) in Y coordinates, as eq. (2.46), (3.50),
    (4.5), (4.34) and (4.55) print it.  One matrix per phi(i, j): summed in pair conditions it is the
    printed (not sufficient) form; the theorems use ``uncertain_phi`` instead."""
    for (M, _, _), e in zip(terms, eps):
        rows[0][0] = rows[0][0] + e * (M @ M.T)
    for (M, N1, N2), e in zip(terms, eps):
        rows.append([N1 @ Y + N2 @ X] + [None] * (len(rows) - 1) + [-e * np.eye(M.shape[1])])
    return rows


def rule_independent_terms(model: TSModel, which: str = "MN") -> tuple[bool, ...]:
    """Per norm-bounded term l: True when its matrices are the same in every rule (``which="MN"``:
    M_il, N_i1l and N_i2l; ``which="M"``: M_il only).  Exact equality, no tolerance."""
    nb = model.norm_bounded
    if nb is None:
        return ()
    mats = {"MN": (nb.M, nb.N1, nb.N2), "M": (nb.M,)}[which]
    return tuple(all(np.array_equal(a[l][i], a[l][0]) for a in mats for i in range(nb.n_rules))
                 for l in range(nb.n_terms))


class UncertainPhi:
    """One term phi(i, j) of a double sum with norm-bounded uncertainty, kept in two parts so that
    ``relax.add_double_sum`` can build *sound* pair conditions:

    * ``head``: the lower-triangular block list of the nominal condition, the linear parts of the
      S-procedure bounds included (eps_l M_il M_il^T in block (0, 0) in Y coordinates);
    * ``rows``: one S-procedure Schur row per uncertainty term, ``(key, R, e, p)``: R (p x k0, on the
      first k0 columns of the head: the first block column, or more for the output channel's
      [N_y1 Y + N_y2 X, N_y3] over the x and w blocks) over -e I_p.  The Schur complement is R^T R / e.

    Each term mu_i mu_j He(M_i Delta_i N_ij) of the closed loop has its own bound
    eps M_i M_i^T + N_ij^T N_ij / eps (Appendix A, eq. A.14/A.19), so a pair condition
    c_1 phi_a + c_2 phi_b (Tanaka-Wang, Lemma A.1, ...) needs the rows of phi_a and of phi_b
    *stacked*, each over its own -c e I block (the relaxation lemmas then hold for the Schur
    complements G_ij).  Summing them entry-wise (the printed eq. 4.6, 2.46, ...) gives
    (N_a + N_b)^T (N_a + N_b) / (2 e) instead of N_a^T N_a / e + N_b^T N_b / e: weaker, not
    sufficient when the uncertainty is rule-dependent (tests/controllers/test_robust_pair_soundness.py
    has a model the printed form certifies whose frozen closed loop is unstable).

    Rows with the same ``key`` (not None) may be summed: the caller gives a key only for a term
    whose summed rows are exact, e.g. in Y coordinates a term with M_il, N_i1l, N_i2l the same in
    every rule (then sum_i mu_i M Delta_i N(mu) = M Delta_bar N(mu), ||Delta_bar|| <= 1, one
    uncertainty with output N(mu) x, and the summed form is its S-procedure bound with
    eps(mu) = sum_i mu_i eps_i).  ``matrix()`` is the printed one-matrix form."""

    def __init__(self, head: list, rows: list):
        self.head = head
        self.rows = rows
        self._head_matrix = None

    @property
    def head_size(self) -> int:
        return int(self.head_matrix().shape[0])

    def head_matrix(self):
        if self._head_matrix is None:
            self._head_matrix = assemble(self.head)
        return self._head_matrix

    def matrix(self):
        """The printed form: head with every row appended (Schur rows summed when phis are summed)."""
        k0 = self.head[0][0].shape[0]
        if any(R.shape[1] != k0 for _, R, _, _ in self.rows):   # rows wider than the first block column
            k = self.head_size
            blocks = [[self.head_matrix()]]
            for _, R, e, p in self.rows:
                k0 = R.shape[1]
                Rk = R if k0 == k else R @ np.hstack([np.eye(k0), np.zeros((k0, k - k0))])
                blocks.append([Rk] + [None] * (len(blocks) - 1) + [-e * np.eye(p)])
            return assemble(blocks)
        blocks = [list(r) for r in self.head]
        for _, R, e, p in self.rows:
            blocks.append([R] + [None] * (len(blocks) - 1) + [-e * np.eye(p)])
        return assemble(blocks)

    @staticmethod
    def combine(terms, extra=None):
        """sum_k c_k phi_k with the uncertainty rows stacked (sound), rows of equal ``key`` summed;
        ``extra`` (head-sized) is added to the head (Liu-Zhang slacks).  terms: [(c, UncertainPhi)]."""
        head = None
        merged: dict = {}
        stacked = []
        for c, v in terms:
            if c == 0:
                continue
            h = c * v.head_matrix()
            head = h if head is None else head + h
            for key, R, e, p in v.rows:
                if key is None:
                    stacked.append((c * R, c * e, p))
                elif key in merged:
                    R0, e0, _ = merged[key]
                    merged[key] = (R0 + c * R, e0 + c * e, p)
                else:
                    merged[key] = (c * R, c * e, p)
        if extra is not None:
            head = head + extra
        k = head.shape[0]
        blocks = [[head]]
        for R, e, p in list(merged.values()) + stacked:
            k0 = R.shape[1]
            Rk = R if k0 == k else R @ np.hstack([np.eye(k0), np.zeros((k0, k - k0))])
            blocks.append([Rk] + [None] * (len(blocks) - 1) + [-e * np.eye(p)])
        return assemble(blocks)

    def completion_slack(self, delta: float) -> np.ndarray:
        """Value of X = H + delta I + R^T (E - delta I)^-1 R (H head, R the stacked rows, E their
        diagonal blocks): if the whole phi <= -2 delta I then X <= -delta I and
        [[H - X, R^T], [R, -E]] <= -delta I (the Liu-Zhang completion of ``relax``)."""
        H = self.head_matrix().value
        X = 0.5 * (H + H.T) + delta * np.eye(H.shape[0])
        for _, R, e, p in self.rows:
            Rv = np.asarray(R.value if hasattr(R, "value") else R, dtype=float)
            Rv = np.hstack([Rv, np.zeros((Rv.shape[0], H.shape[0] - Rv.shape[1]))])
            ev = float(np.asarray(e.value if hasattr(e, "value") else e).reshape(-1)[0])
            X = X + Rv.T @ Rv / (ev - delta)
        return X


def uncertain_phi(rows: list, model: TSModel, i: int, eps, Y, X, *, n_aug: int = 0,
                  repeat_n1: bool = False) -> UncertainPhi:
    """``with_uncertainty`` for phi(i, j), kept as an ``UncertainPhi`` for ``relax.add_double_sum``:
    sum_l eps_l M_il M_il^T in block (0, 0) and one row N_i1l Y + N_i2l X over -eps_l I per term;
    a term whose M, N1, N2 are the same in every rule gets a key (its rows may be summed)."""
    terms = uncertainty_terms(model, i, n_aug=n_aug, repeat_n1=repeat_n1)
    common = rule_independent_terms(model, "MN")
    head = [list(r) for r in rows]
    for (M, _, _), e in zip(terms, eps):
        head[0][0] = head[0][0] + e * (M @ M.T)
    unc = [(("rule-independent term", l) if common[l] else None, N1 @ Y + N2 @ X, e, M.shape[1])
           for l, ((M, N1, N2), e) in enumerate(zip(terms, eps))]
    return UncertainPhi(head, unc)


def output_epsilon_vars(prob: LMIProblem, model: TSModel, eq: str) -> list:
    """One multiplier eps_y_l > 0 per term of the model's output uncertainty (shared over the rules)."""
    return _channel_epsilons(prob, model.output_uncertainty, "y", eq)


def _channel_epsilons(prob: LMIProblem, channel, tag: str, eq: str) -> list:
    """One multiplier eps_<tag>_l > 0 per term of ``channel`` (a ``ChannelNormBounded``)."""
    eps = [prob.scalar(f"eps_{tag}_{l + 1}") for l in range(channel.n_terms)]
    for l, e in enumerate(eps):
        prob.lmi(f"{eq} epsilon_{tag} > 0", f"eps_{tag}_{l + 1}", [[e]], sense=">")
    return eps


def output_uncertainty_rows(model: TSModel, i: int, eps_y, Y, X, Sq: np.ndarray):
    """The S-procedure of the output channel's uncertainty for rule i in Y coordinates, for a head whose
    block columns are [x, w, z] (the bounded-real form of Thm 4.4):

    [dC_i + dDu_i K_j, dDw_i] = sum_l M_yil F_yil [N_y1il + N_y2il K_j, N_y3il] (eq. 1.1/2.4) enters the
    z row as He(e_z Sq M_yil F_yil [N_y1il Y + N_y2il X_j, N_y3il, 0]), bounded (Petersen's lemma, as
    Appendix A eq. A.14 bounds the state terms) by eps_y_l Sq M M^T Sq in block (z, z) plus
    R^T R / eps_y_l with R = [N_y1il Y + N_y2il X_j, N_y3il].

    Returns (the sum of the eps_y_l Sq M M^T Sq, to add to block (z, z); the rows ``(key, R, eps_y_l, p_l)``
    of ``UncertainPhi``, keyed for terms whose M_y, N_y are the same in every rule)."""
    return _channel_rows(model.output_uncertainty, i, eps_y, Y, X, Sq, "rule-independent output term")


def _channel_rows(channel, i: int, eps, Y, X, left, key: str):
    """The S-procedure terms of ``channel`` (a ``ChannelNormBounded`` over [x, u, w]) for rule i: the
    sum of eps_l (L M)(L M)^T (``left`` L, None: the identity) and the rows (key, R, eps_l, p_l) with
    R = [N1 Y + N2 X, N3] (the N3 column only when w is there)."""
    n, _, nw = channel.split
    E1 = np.hstack([np.eye(n), np.zeros((n, nw))])
    E2 = np.hstack([np.zeros((nw, n)), np.eye(nw)])
    common = channel.rule_independent()
    add, rows = 0.0, []
    for l, e in enumerate(eps):
        M, N1, N2, N3 = channel.blocks(l, i)
        LM = M if left is None else left @ M
        add = add + e * (LM @ LM.T)
        R = N1 @ Y + N2 @ X
        if nw:
            R = R @ E1 + N3 @ E2
        rows.append(((key, l) if common[l] else None, R, e, M.shape[1]))
    return add, rows


def state_channel_epsilon_vars(prob: LMIProblem, model: TSModel, eq: str) -> list:
    """One multiplier eps_s_l > 0 per term of the model's state-channel uncertainty (shared over the rules)."""
    return _channel_epsilons(prob, model.state_channel_uncertainty, "s", eq)


def state_channel_rows(model: TSModel, i: int, eps_s, Y, X):
    """The S-procedure of the state channel's uncertainty with the dB_w column for rule i in Y coordinates,
    for a head whose block columns are [x, w, ...] (the bounded-real form of Thm 4.4):

    [dA_i + dB_i K_j, dB_wi] = sum_l M_il F_il [N1_il + N2_il K_j, N3_il] (eq. 1.1/2.4) enters the head as
    He(e_x M_il F_il [N1_il Y + N2_il X_j, N3_il, 0]) (block (x, x): dA Y + dB X_j; block (x, w): dB_w),
    bounded (Petersen's lemma, Appendix A eq. A.14) by eps_s_l M M^T in block (x, x) plus R^T R / eps_s_l
    with R = [N1_il Y + N2_il X_j, N3_il].

    Returns (the sum of the eps_s_l M M^T, to add to block (x, x); the rows ``(key, R, eps_s_l, p_l)`` of
    ``UncertainPhi``, keyed for terms whose M, N are the same in every rule)."""
    return _channel_rows(model.state_channel_uncertainty, i, eps_s, Y, X, None,
                         "rule-independent state-channel term")


def refuse_state_channel(model: TSModel, theorem: str) -> None:
    """ValueError for a theorem that would drop the model's state-channel uncertainty [dA dB dB_w] = M F N
    (eq. 1.1/2.4, ``TSModel.state_channel_uncertainty``); ``hinf_stabilize`` is the theorem that uses it."""
    if getattr(model, "state_channel_uncertainty", None) is not None:
        raise ValueError(f"{theorem}: model {model.name!r} has state-channel uncertainty [dA dB dB_w] "
                         "(state_channel_uncertainty) that this theorem does not use; hinf_stabilize does, or drop "
                         "it with model.with_(state_channel_uncertainty=None)")


def refuse_output_channel(model: TSModel, theorem: str) -> None:
    """ValueError for a theorem that reads y = C_i x and would drop the model's feed-through Du, Dw or output
    uncertainty (eq. 1.1/2.4) without a word; ``hinf_stabilize`` is the theorem that uses them."""
    if model.has_output_channel:
        what = [k for k in ("Du", "Dw", "output_uncertainty") if getattr(model, k) is not None]
        raise ValueError(f"{theorem}: model {model.name!r} has an output channel beyond y = C_i x ({', '.join(what)}) "
                         "that this theorem does not use; hinf_stabilize (Thm 4.4 with the output channel) does, "
                         "or drop them with model.with_(Du=None, Dw=None, output_uncertainty=None)")


def epsilon_vars(prob: LMIProblem, model: TSModel, per_rule: bool, eq: str):
    """Scalar multipliers eps (shared over rules: eps[l]; per rule: eps[i][l]), each > 0."""
    names = epsilon_names(model, per_rule)
    if per_rule:
        eps = [[prob.scalar(nm) for nm in row] for row in names]
        flat = [(nm, e) for row_n, row in zip(names, eps) for nm, e in zip(row_n, row)]
    else:
        eps = [prob.scalar(nm) for nm in names]
        flat = list(zip(names, eps))
    for nm, e in flat:
        prob.lmi(f"{eq} epsilon > 0", nm, [[e]], sense=">")
    return eps


def epsilon_names(model: TSModel, per_rule: bool):
    """Variable names of ``epsilon_vars`` (nested per rule when ``per_rule``), for ``finish``."""
    L = model.norm_bounded.n_terms
    if per_rule:
        return [[f"eps_{i + 1}_{l + 1}" for l in range(L)] for i in range(model.n_rules)]
    return [f"eps_{l + 1}" for l in range(L)]


def gain_limit(prob: LMIProblem, Y, Xs, a1: float, a2: float, eq: str = "(4.77)-(4.78)"):
    """Remark 4.1: Y > a1 I (4.77) and [[-a2 I, *], [X_j^T, -I]] < 0 (4.78), i.e.
    ||X_j||^2 < a2, so ||K_j|| = ||X_j Y^-1|| < sqrt(a2)/a1.  (4.79)-(4.80) is the same
    with X_j = [X1_j, X2_j]."""
    if not (a1 > 0 and a2 > 0):
        raise ValueError(f"gain limits need a1 > 0 and a2 > 0, got a1={a1!r}, a2={a2!r}")
    k = Y.shape[0]
    prob.lmi(f"{eq} Y > a1 I", "Y", Y - a1 * np.eye(k), sense=">")
    for j, X in enumerate(Xs):
        m = X.shape[0]
        prob.lmi(f"{eq} ||X_j|| limit", f"j={j + 1}", [[-a2 * np.eye(m)], [X.T, -np.eye(X.shape[1])]], sense="<")


#: Input scaling is applied only when ||A|| / ||B_:j|| leaves [1 / INPUT_SCALE_RANGE, INPUT_SCALE_RANGE]:
#: the library models lie within [0.03, 102], so their designs are untouched.
INPUT_SCALE_RANGE = 1e4


def input_scaling(model: TSModel) -> np.ndarray:
    """Diagonal input scaling S (m,), powers of 2, for a badly scaled model: the gain variables are
    then written X_j = diag(S) Xh_j with Xh_j the solver's variables (an exact change of variables:
    every LMI keeps its meaning, only the solver's data are better scaled, as with the input
    scaling u = diag(S) v of the model).  S_j = 2^round(log2(max_i ||A_i|| / max_i ||B_i[:, j]||)) when
    that ratio is outside [1e-4, 1e4] (x' = 1e8 [[0, 1], [2, 0]] x + [0; 1] u needs gains ~1e8 against
    a Lyapunov matrix ~1), else 1."""
    a = problem_scale(model)
    S = np.ones(model.n_inputs)
    for j in range(model.n_inputs):
        b = max(float(np.linalg.norm(B[:, j])) for B in model.B)
        if b > 0 and not (1.0 / INPUT_SCALE_RANGE <= a / b <= INPUT_SCALE_RANGE):
            S[j] = 2.0 ** np.round(np.log2(a / b))
    return S


def gains_from(Xs, Y) -> np.ndarray:
    """K_j = X_j Y^-1 for all j (solved, not inverted)."""
    Y = 0.5 * (Y + Y.T)
    return np.stack([np.linalg.solve(Y, X.T).T for X in Xs])


def trace_of(V):
    """trace(V) of a square expression as sum_k e_k' V e_k (only ``@`` and ``+``, so it stays within
    the engine's expression contract)."""
    n = V.shape[0]
    eye = np.eye(n)
    return sum(eye[k:k + 1] @ V @ eye[:, k:k + 1] for k in range(n))


def model_terms(model: TSModel, theorem: str, *, robust: bool | None = None, can_robust: bool = True,
                affine: bool = False, operating_point=None, output_channel: bool = False) -> bool:
    """Refuse every model term a theorem would otherwise drop without a word; return the resolved
    ``robust`` flag.

    * descriptor matrices E_i (thesis Ch. 5): no theorem here uses them -> ValueError;
    * affine terms a0_i (Table 2.3, eq. 2.50): only theorems with ``affine=True`` accept them, and
      only with an ``operating_point`` (the virtual desired state x_d of Appendix A, eq. A.4-A.8);
    * uncertainty (norm-bounded or parametric): ``robust=None`` means "use it if the model has it";
      a theorem without a robust form (``can_robust=False``) refuses an uncertain model unless the
      caller says ``robust=False`` (design for the nominal model, recorded in the result);
      ``robust=True`` needs norm-bounded data (parametric-only models must be converted with
      ``models.library.parametric_to_norm_bounded`` first);
    * ``output_channel=True`` (a theorem that uses the output uncertainty M_y F_y N_y and the state-channel
      uncertainty [dA dB dB_w] = M F N of eq. 2.4): those count too, so ``robust=True`` needs norm-bounded,
      output or state-channel uncertainty; any other theorem refuses state-channel uncertainty unless the
      caller says ``robust=False`` (it carries dB_w, which no other theorem has a place for).
    """
    name = model.name
    if model.E is not None:
        raise ValueError(f"{theorem}: model {name!r} is a descriptor model (E_i given); this theorem assumes "
                         "E = I and would ignore E -- use a descriptor theorem (thesis Ch. 5)")
    if model.a0 is not None:
        if not affine:
            raise ValueError(f"{theorem}: model {name!r} has affine terms a0_i, which this theorem cannot use "
                             "(its conditions are for x' = A x + B u); stabilize, robust_stabilize, "
                             "analyze_quadratic and analyze_slack accept them with operating_point=x_d "
                             "(thesis Appendix A, eq. A.4-A.8)")
        if operating_point is None:
            raise ValueError(f"{theorem}: model {name!r} has affine terms a0_i; regulation to x = 0 is not "
                             "possible with them -- give operating_point=x_d (the virtual desired state of "
                             "thesis Appendix A, eq. A.4-A.8)")
    has_nb, has_par = model.norm_bounded is not None, model.parametric is not None
    has_out = output_channel and model.output_uncertainty is not None
    has_sc = model.state_channel_uncertainty is not None
    if has_sc and not output_channel and robust is not False:
        refuse_state_channel(model, theorem)
    has_sc = has_sc and output_channel
    if robust is None:
        if (has_nb or has_par) and not can_robust:
            kind = "norm-bounded" if has_nb else "parametric"
            raise ValueError(f"{theorem}: model {name!r} carries {kind} uncertainty that this theorem does not "
                             "use; pass robust=False to design for the nominal model, or use a robust theorem")
        robust = has_nb or has_par or has_out or has_sc
    if robust:
        if not can_robust:
            raise ValueError(f"{theorem} has no robust form; robust=True is not available")
        if not has_nb and (has_par or not (has_out or has_sc)):
            what = "only parametric uncertainty (convert it with parametric_to_norm_bounded)" if has_par \
                else "no uncertainty"
            raise ValueError(f"{theorem}: the robust form needs norm-bounded uncertainty; model {name!r} has {what}")
    return bool(robust)


def operating_point(model: TSModel, x_d, tol: float = 1e-9) -> dict:
    """Virtual desired state of thesis Appendix A (eq. A.4-A.8) for x' = sum mu_i (A_i x + B_i u + a0_i).

    With the feedforward u_d(mu) = -B_mu^+ (A_mu x_d + a0_mu) (B_mu = sum mu_i B_i, ^+ the
    pseudo-inverse) and u = sum mu_j K_j (x - x_d) + u_d, the error e = x - x_d obeys exactly
    e' = sum_i sum_j mu_i mu_j (A_i + B_i K_j) e (eq. A.8), provided A_mu x_d + a0_mu lies in the range
    of B_mu for every mu.  That is checked here for input matrices with a common range (then the
    residual is affine in mu and vanishes everywhere iff it vanishes at every rule); other models
    raise ValueError.  For the buck converter (eq. 2.50) this u_d is the feedforward
    (x2d + V_D)/(V_in + V_D - R_M x1) of eq. (2.51) and forces x1d = x2d/R.
    Returns {"x_d", "u_d_at_rules" (u_d at mu = e_i), "residual"}.
    """
    n, r = model.n_states, model.n_rules
    x_d = np.asarray(x_d, dtype=float).reshape(-1)
    if x_d.size != n or not np.all(np.isfinite(x_d)):
        raise ValueError(f"operating_point must be {n} finite numbers, got {x_d.tolist()}")
    a0 = np.zeros((r, n)) if model.a0 is None else model.a0
    Bs = np.concatenate(list(model.B), axis=1)
    rank_all = np.linalg.matrix_rank(Bs)
    if any(np.linalg.matrix_rank(B) != rank_all for B in model.B):
        raise ValueError(f"operating point: the input matrices B_i of model {model.name!r} do not share one "
                         "range, so the feedforward of Appendix A cannot be checked at the rules")
    U, S, _ = np.linalg.svd(Bs)
    Ur = U[:, :rank_all]
    f = np.einsum("rij,j->ri", model.A, x_d) + a0                    # A_i x_d + a0_i
    res = f - f @ Ur @ Ur.T
    scale = max(1.0, float(np.abs(f).max()))
    worst = float(np.abs(res).max())
    if worst > tol * scale:
        i = int(np.argmax(np.abs(res).max(axis=1)))
        raise ValueError(f"operating point x_d = {x_d.tolist()} cannot be held: A_i x_d + a0_i leaves the range of "
                         f"B_i (rule {i + 1}, residual {res[i].tolist()})")
    u_d = np.stack([-np.linalg.lstsq(model.B[i], f[i], rcond=None)[0] for i in range(r)])
    return {"x_d": x_d, "u_d_at_rules": u_d, "residual": worst}


def feedforward(model: TSModel, x_d, mu) -> np.ndarray:
    """u_d(mu) = -B_mu^+ (A_mu x_d + a0_mu) of ``operating_point`` at memberships ``mu`` (r,)."""
    return model.holding_input(x_d, mu)
