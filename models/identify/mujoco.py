"""T-S fuzzy models of any MJCF by sampling MuJoCo (thesis Chapter 2's identification, with
MuJoCo as the "nonlinear equation").

The state is declared in terms of the model: ``"q:NAME"`` (position of the 1-dof hinge/slide
joint NAME) and ``"v:NAME"`` (its velocity), optionally through a constant invertible linear map
``x = T [q...; v...]`` (e.g. absolute angles = sums of relative ones).  Inputs are actuator
names; u is the actuator's ``ctrl``, so the force on the joint is gear * u (MuJoCo applies the
gear).  Degrees of freedom not in the state are held at their reference position ``qpos0`` with
zero velocity at every sample (their accelerations are free: e.g. the cart of a cart-pole, which
thesis eq. 2.47 eliminates, still accelerates); unlisted actuators get ctrl = 0.

``MujocoSystem.xdot(X, U)`` (:mod:`models.identify.mujoco_system`) gives x' from MuJoCo itself:
set qpos, qvel, ctrl, ``mj_forward``, read ``qacc`` (passive forces, damping, gravity and any
active constraint included).

``identify_mujoco`` samples the domain (grid or Sobol, ``scipy.stats.qmc``), bounds x' over mass
ranges by evaluating the model at their bounds (interval parameters, Sec. 2.3: the function's
family is the set of mass values), fits each row by the Chapter 2 LP (2.17) or by
membership-weighted least squares with the residual covered by interval bounds, turns the bounds
into the norm-bounded form (2.35)-(2.40) and reports the coverage on a fresh validation set.

``find_equilibrium`` solves x'(x, u) = 0 near a guess (minimum-norm Gauss-Newton steps, so free
directions such as a cart's position stay at the guess); ``linearize`` returns the one-rule
``TSModel`` about it (central differences of x'), with the operating point stored so that PDC
policies act on deviations (``TSModel.x_eq``, ``u_eq``).
"""
from __future__ import annotations

import math
import time
import warnings
from typing import Mapping, Sequence

import numpy as np

from ..fuzzy import Premise, RuleBase
from ..resources import check_memory
from ..ts_model import Domain, TSModel
from .lp import identify_ts
from .mujoco_system import MujocoSystem, _load, _mujoco  # noqa: F401
from .partition import uniform_premise

__all__ = ["MujocoSystem", "identify_mujoco", "find_equilibrium", "linearize", "validate_coverage",
           "sample_domain", "sample_count", "identification_bytes", "parse_premises"]


def sample_domain(state_box, input_box, n: int | None = None, *, sampler: str = "sobol", grid=None,
                  seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Samples (X, U) of the box: a Sobol sequence of n points (scrambled, ``seed``) or a grid
    with ``grid`` points per dimension (states then inputs)."""
    from scipy.stats import qmc
    sb = np.asarray(state_box, dtype=float).reshape(-1, 2)
    ib = np.asarray(input_box, dtype=float).reshape(-1, 2)
    box = np.vstack([sb, ib])
    d = box.shape[0]
    if sampler == "grid":
        ks = [int(grid)] * d if np.ndim(grid) == 0 else [int(k) for k in grid]
        if len(ks) != d or min(ks) < 1:
            raise ValueError(f"grid needs one positive count per dimension ({d}), got {grid!r}")
        axes = [np.linspace(lo, hi, k) if k > 1 else np.array([0.5 * (lo + hi)]) for (lo, hi), k in zip(box, ks)]
        # the product in itertools.product order (last axis fastest), as one (N, d) array
        P = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d) if d else np.zeros((1, 0))
    elif sampler == "sobol":
        if n is None or int(n) < 1:
            raise ValueError(f"a Sobol sample needs a positive number of samples, got {n!r}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # balance warning for n not a power of 2
            P = (qmc.scale(qmc.Sobol(d, scramble=True, seed=seed).random(int(n)), box[:, 0],
                           np.where(box[:, 1] > box[:, 0], box[:, 1], box[:, 0] + 1e-300))
                 if d else np.zeros((int(n), 0)))
    else:
        raise ValueError(f"sampler must be 'sobol' or 'grid', got {sampler!r}")
    return P[:, :sb.shape[0]], P[:, sb.shape[0]:]


def sample_count(d: int, n: int | None = None, *, sampler: str = "sobol", grid=None) -> int:
    """How many samples :func:`sample_domain` draws in ``d`` dimensions (without drawing them):
    ``n`` for Sobol, the product of the ``grid`` counts for a grid (ValueError naming a bad one)."""
    if sampler == "grid":
        ks = [grid] * d if np.ndim(grid) == 0 else list(grid)
        try:
            ks = [int(k) for k in ks]
        except (TypeError, ValueError):
            raise ValueError(f"grid needs one positive count per dimension ({d}), got {grid!r}") from None
        if len(ks) != d or (ks and min(ks) < 1):
            raise ValueError(f"grid needs one positive count per dimension ({d}), got {grid!r}")
        return math.prod(ks)
    if sampler == "sobol":
        if n is None or int(n) < 1:
            raise ValueError(f"a Sobol sample needs a positive number of samples, got {n!r}")
        return int(n)
    raise ValueError(f"sampler must be 'sobol' or 'grid', got {sampler!r}")


def identification_bytes(n_samples: int, n: int, m: int, rules: int, *, affine: bool = False,
                         mass_models: int = 1, validation_samples: int = 0) -> tuple[int, str]:
    """(bytes, how): the peak memory of identifying ``n_samples`` samples of ``n`` states and
    ``m`` inputs with ``rules`` rules (an estimate, upwards): the samples and x' bounds (one
    (N, n) array per mass-grid model, ``mass_models``), the memberships, the dense regressor
    products mu_j (x) v_j of :func:`models.identify.lp._kron_rows` and the LP's 3N sparse rows
    of at most 2 r nv + 1 entries, 160 bytes per entry: the blocks, their stacking and HiGHS's
    row- and column-wise copies for both LP stages (measured: 200000 grid samples of a 3-rule
    cart-pole pendulum, 2 states and 1 input, peak 1.9 GB = 8.6 kB per sample; this estimate
    9.3 kB); the validation set's samples, bounds and memberships besides."""
    nv = n + m + (1 if affine else 0)
    dense = 8 * ((n + m) + n * (mass_models + 2) + rules + rules * nv)
    per = dense + 3 * (2 * rules * nv + 1) * 160
    need = int(n_samples) * per + int(validation_samples) * dense
    how = f"{n_samples} samples x {per} bytes ({rules} rules, {nv} regressors)"
    if validation_samples:
        how += f" + {validation_samples} validation samples x {dense} bytes"
    return need, how


def parse_premises(premises, state_names: Sequence[str], state_box) -> RuleBase:
    """A RuleBase from premise specs: a RuleBase as is; otherwise a list of
    "STATE:K" (K uniform triangles over the state's domain), "STATE:abs:K" (on |x|, over
    [0, max |x|]), "STATE:c1,c2,..." / "STATE:abs:c1,..." (given centres), or tuples
    (STATE, K | centres[, transform]).  STATE is a state name or index.  An empty list gives
    one rule (the linear model)."""
    if isinstance(premises, RuleBase):
        return premises
    if not premises:
        return RuleBase(premises=(), rules=({},))
    sb = np.asarray(state_box, dtype=float)
    out: list[Premise] = []
    for spec in premises:
        if isinstance(spec, Premise):
            out.append(spec)
            continue
        if isinstance(spec, str):
            parts = spec.rsplit(":", 2) if spec.count(":") >= 2 and spec.rsplit(":", 2)[1] in ("abs", "identity") \
                else spec.rsplit(":", 1)
            if len(parts) == 3:
                name, transform, sets = parts
            elif len(parts) == 2:
                (name, sets), transform = parts, "identity"
            else:
                raise ValueError(f"premise {spec!r}: use STATE:K, STATE:abs:K or STATE:c1,c2,...")
            sets = sets.split(",") if "," in sets else sets
        else:
            name, sets, *rest = spec
            transform = rest[0] if rest else "identity"
        if isinstance(name, (int, np.integer)):
            k = int(name)
        elif name in state_names:
            k = list(state_names).index(name)
        elif str(name).isdigit():
            k = int(name)
        else:
            raise ValueError(f"premise on unknown state {name!r}; states are {list(state_names)}")
        if not 0 <= k < len(state_names):
            raise ValueError(f"premise state index {k} out of range for {len(state_names)} states")
        lo, hi = sb[k]
        if transform == "abs":
            lo, hi = (0.0 if lo <= 0 <= hi else min(abs(lo), abs(hi))), max(abs(lo), abs(hi))
        elif transform != "identity":
            raise ValueError(f"premise {spec!r}: transform must be 'identity' or 'abs', got {transform!r}")
        pname = f"{'abs_' if transform == 'abs' else ''}{state_names[k]}"
        try:
            if isinstance(sets, (list, tuple, np.ndarray)):
                p = uniform_premise(pname, k, lo, hi, 0, transform=transform, centers=[float(c) for c in sets])
            else:
                p = uniform_premise(pname, k, lo, hi, int(sets), transform=transform)
        except ValueError as exc:
            raise ValueError(f"degenerate premise {spec!r}: {exc}") from None
        out.append(p)
    return RuleBase(tuple(out))


def find_equilibrium(system: MujocoSystem, x_guess=None, u_guess=None, *, free_states=None, free_inputs=True,
                     tol: float = 1e-10, max_iter: int = 50, step: float = 1e-6, mass_model=None):
    """(x_eq, u_eq) with x'(x_eq, u_eq) = 0 near the guess (default zeros).

    Unknowns: the states in ``free_states`` (default: the positions "q:..." entries when the
    map is the identity, all states otherwise) and, if ``free_inputs``, the inputs; the others
    stay at the guess.  Minimum-norm Gauss-Newton steps on central-difference Jacobians, so
    directions that do not affect x' (a cart's position) do not move.  Raises ValueError if
    the residual does not fall below ``tol`` (scaled) in ``max_iter`` steps.
    """
    n, m = system.n, system.m
    x = np.zeros(n) if x_guess is None else np.asarray(x_guess, dtype=float).reshape(n).copy()
    u = np.zeros(m) if u_guess is None else np.asarray(u_guess, dtype=float).reshape(m).copy()
    if free_states is None:
        free_states = [k for k, (kind, *_) in enumerate(system.raw) if kind == "q"] if system.identity_map \
            else list(range(n))
    fs = [int(k) for k in free_states]
    fu = list(range(m)) if free_inputs else []

    def f(x, u):
        return system.xdot(x[None], u[None], model=mass_model)[0]

    r = f(x, u)
    scale = 1.0 + np.abs(r).max()
    for _ in range(max_iter):
        if np.abs(r).max() <= tol * scale:
            break
        A, B = _jacobians(f, x, u, step)
        J = np.hstack([A[:, fs], B[:, fu]])
        dz = np.linalg.lstsq(J, -r, rcond=1e-10)[0]
        if not np.all(np.isfinite(dz)):
            raise ValueError("equilibrium search diverged (non-finite step)")
        # backtracking on |r|
        for alpha in (1.0, 0.5, 0.25, 0.125, 0.0625):
            xn, un = x.copy(), u.copy()
            xn[fs] += alpha * dz[:len(fs)]
            un[fu] += alpha * dz[len(fs):]
            rn = f(xn, un)
            if np.abs(rn).max() < np.abs(r).max():
                break
        x, u, r = xn, un, rn
    if not np.abs(r).max() <= tol * scale:
        raise ValueError(f"no equilibrium found near the guess: |x'| = {np.abs(r).max():.3g} after {max_iter} "
                         f"steps (free states {fs}, free inputs {fu}); give another guess or free more variables")
    return x, u


def _jacobians(f, x, u, step):
    n, m = x.size, u.size
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    for k in range(n):
        h = step * max(1.0, abs(x[k]))
        e = np.zeros(n)
        e[k] = h
        A[:, k] = (f(x + e, u) - f(x - e, u)) / (2 * h)
    for k in range(m):
        h = step * max(1.0, abs(u[k]))
        e = np.zeros(m)
        e[k] = h
        B[:, k] = (f(x, u + e) - f(x, u - e)) / (2 * h)
    return A, B


def linearize(system_or_mjcf, state=None, inputs=None, *, x_guess=None, u_guess=None, free_states=None,
              free_inputs=True, state_map=None, step: float = 1e-6, name: str = "linearized", **kw) -> TSModel:
    """One-rule ``TSModel`` about the model's actual equilibrium (found, not assumed):
    dx' = A (x - x_eq) + B (u - u_eq), A, B by central differences of MuJoCo's x', with
    ``x_eq``/``u_eq`` stored so that PDC policies act on deviations."""
    system = system_or_mjcf if isinstance(system_or_mjcf, MujocoSystem) else \
        MujocoSystem(system_or_mjcf, state, inputs, state_map=state_map, **kw)
    x_eq, u_eq = find_equilibrium(system, x_guess, u_guess, free_states=free_states, free_inputs=free_inputs)

    def f(x, u):
        return system.xdot(x[None], u[None])[0]

    A, B = _jacobians(f, x_eq, u_eq, step)
    return TSModel.linear(A, B, x_eq=x_eq, u_eq=u_eq, name=name, state_names=system.state_names,
                          input_names=system.input_names,
                          source=f"linearized from MuJoCo ({system.source}) about its equilibrium",
                          meta={"identification": {"method": "linearize", "mjcf": system.source,
                                                   "state": list(system.state_entries),
                                                   "inputs": list(system.input_names),
                                                   "state_map": system.T.tolist(),
                                                   "residual": float(np.abs(f(x_eq, u_eq)).max())}})


def validate_coverage(model: TSModel, X, U, f_lo, f_hi, *, tol: float = 1e-7) -> dict:
    """Does the norm-bounded model contain x' at every sample?

    The blended residual f - sum mu_i (A_i x + B_i u [+ a0_i]) must lie in the set reachable by
    sum_i mu_i M_i Delta_i (N1_i x + N2_i u), |Delta| <= 1; for the scalar terms of eq. (2.35)-
    (2.40) the reachable half-width of row l is sum_i mu_i sum_t |M_t[i, l]| |N1_t[i] x + N2_t[i] u|,
    computed here from the M, N matrices themselves (not from the LP's dtheta).
    Works in the model's coordinates (deviations when it has an operating point).  A sample
    counts as outside if it exceeds the band by more than ``tol`` (1 + |x'|) (the LP solver's
    feasibility tolerance is ~1e-7 relative).
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    U = np.atleast_2d(np.asarray(U, dtype=float))
    if model.x_eq is not None:
        X = X - model.x_eq
        U = U - model.u_eq
    mu = np.atleast_2d(model.memberships(X))
    nom = np.einsum("jr,rik,jk->ji", mu, model.A, X) + np.einsum("jr,rik,jk->ji", mu, model.B, U)
    if model.a0 is not None:
        nom = nom + mu @ model.a0
    half = np.zeros_like(nom)
    nb = model.norm_bounded
    if nb is not None:
        for M, N1, N2 in zip(nb.M, nb.N1, nb.N2):
            if M.shape[2] != 1:
                raise ValueError("validate_coverage handles the scalar terms of eq. (2.35)-(2.40) only")
            nv = np.einsum("rk,jk->jr", N1[:, 0, :], X) + np.einsum("rk,jk->jr", N2[:, 0, :], U)
            half += np.einsum("jr,ri,jr->ji", mu, np.abs(M[:, :, 0]), np.abs(nv))
    if "delta_a0" in model.meta:
        half += mu @ np.asarray(model.meta["delta_a0"], dtype=float)
    over = np.maximum(f_hi - (nom + half), (nom - half) - f_lo)
    scale = tol * (1.0 + np.abs(f_hi))
    outside = np.any(over > scale, axis=1)
    return {"n_samples": int(X.shape[0]), "coverage": float(1.0 - outside.mean()),
            "n_outside": int(outside.sum()), "worst_excess": float(over.max()),
            "mean_half_width": np.mean(half, axis=0).tolist()}


def identify_mujoco(mjcf_or_model, *, state: Sequence[str], inputs: Sequence[str], domain,
                    input_domain=None, premises=(), state_map=None, state_names=None, samples: int = 2048,
                    sampler: str = "sobol", grid=None, method: str = "interval", affine: bool = False,
                    about_equilibrium: bool = False, x_guess=None, u_guess=None,
                    mass_ranges: Mapping[str, tuple[float, float]] | None = None, mass_points: int = 2,
                    inflate: float = 0.0, validation_samples: int = 1024, seed: int = 0,
                    name: str = "identified", known_rows=None) -> TSModel:
    """A T-S model of an MJCF by sampling MuJoCo (see module docstring).

    domain : (n, 2) state box; input_domain : (m, 2) input box (default: the actuators'
    ctrlrange).  premises : see ``parse_premises`` (empty: one rule).  method : "interval"
    (LP 2.17), "ls" (weighted least squares + residual covering) or "skrjanc" (baseline).  about_equilibrium : find
    the equilibrium first and identify the homogeneous model in deviations (x - x_eq, u - u_eq),
    stored in the model; otherwise absolute coordinates (as the thesis's models).
    mass_ranges : {body: (lo, hi)} interval parameters, bounds of x' from the model at their
    grid (``mass_points`` per range; 2 = the bounds).  inflate : relative widening of the
    identified half-widths (safety margin for unseen samples).  The model's meta records the
    LP sizes, lambda per row, the training and validation coverage and timings.
    """
    system = MujocoSystem(mjcf_or_model, state, inputs, state_map=state_map, state_names=state_names)
    sb = np.asarray(domain, dtype=float)
    if input_domain is None:
        rngs = system.input_ranges()
        if any(r is None for r in rngs):
            missing = [nm for nm, r in zip(system.input_names, rngs) if r is None]
            raise ValueError(f"actuators {missing} have no ctrlrange: give input_domain")
        input_domain = rngs
    ib = np.asarray(input_domain, dtype=float).reshape(-1, 2)
    system.check_domain(sb, ib)
    if not inflate >= 0:
        raise ValueError(f"inflate must be >= 0, got {inflate!r}")
    x_eq = u_eq = None
    if about_equilibrium:
        x_eq, u_eq = find_equilibrium(system, x_guess, u_guess)
    rb = parse_premises(premises, system.state_names, sb - (0 if x_eq is None else x_eq[:, None]))
    n_samples = sample_count(sb.shape[0] + ib.shape[0], samples, sampler=sampler, grid=grid)
    n_mass = int(mass_points) ** len(mass_ranges or {})
    need, how = identification_bytes(n_samples, sb.shape[0], ib.shape[0], rb.n_rules, affine=affine,
                                     mass_models=n_mass,
                                     validation_samples=sample_count(0, validation_samples))
    check_memory(need, how, "the identification",
                 "use fewer --samples or a coarser --grid (the count is the product of its entries)")
    t0 = time.perf_counter()
    X, U = sample_domain(sb, ib, samples, sampler=sampler, grid=grid, seed=seed)
    n_before = system.n_evals
    f_lo, f_hi = system.xdot_bounds(X, U, mass_ranges, mass_points)
    t_sample = time.perf_counter() - t0
    n_sampled = system.n_evals - n_before
    Xd, Ud = (X, U) if x_eq is None else (X - x_eq, U - u_eq)
    fit = {"interval": "LP eq. 2.17", "ls": "weighted least squares"}.get(method, "Skrjanc et al. LP")
    try:
        model = identify_ts(name, rb, Xd, Ud, f_lo, f_hi, affine=affine, method=method, rows=known_rows,
                            state_names=system.state_names, input_names=system.input_names,
                            domain=Domain(state=tuple(map(tuple, sb - (0 if x_eq is None else x_eq[:, None]))),
                                          input=tuple(map(tuple, ib - (0 if u_eq is None else u_eq[:, None])))),
                            source=f"identified from MuJoCo ({system.source}), thesis Ch. 2 "
                                   f"({fit})")
    except ValueError as exc:
        raise ValueError(f"identification of {system.source}: {exc}") from None
    if inflate > 0 and model.norm_bounded is not None:
        from ..uncertainty import NormBounded
        ident = model.meta["identification"]
        dA = np.asarray(ident["delta_A"]) * (1 + inflate)
        dB = np.asarray(ident["delta_B"]) * (1 + inflate)
        meta = dict(model.meta)
        meta["identification"] = dict(ident, delta_A=dA.tolist(), delta_B=dB.tolist(), inflate=inflate)
        if "delta_a0" in meta:
            meta["delta_a0"] = (np.asarray(meta["delta_a0"]) * (1 + inflate)).tolist()
        model = model.with_(norm_bounded=NormBounded.from_interval_bounds(dA, dB), meta=meta)
    if x_eq is not None:
        model = model.with_(x_eq=x_eq, u_eq=u_eq)
    train = validate_coverage(model, X, U, f_lo, f_hi)
    Xv, Uv = sample_domain(sb, ib, validation_samples, sampler="sobol", seed=seed + 7919)
    v_lo, v_hi = system.xdot_bounds(Xv, Uv, mass_ranges, mass_points)
    val = validate_coverage(model, Xv, Uv, v_lo, v_hi)
    meta = dict(model.meta)
    meta["identification"] = dict(meta["identification"], mjcf=system.source, state=list(system.state_entries),
                                  inputs=list(system.input_names), state_map=system.T.tolist(),
                                  mass_ranges={k: list(v) for k, v in (mass_ranges or {}).items()},
                                  sampler=sampler, seed=seed, sample_time_s=t_sample,
                                  n_mujoco_evals=int(n_sampled), samples_per_s=n_sampled / max(t_sample, 1e-12),
                                  train_coverage=train, validation=val)
    return model.with_(meta=meta)
