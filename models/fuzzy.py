"""Takagi-Sugeno fuzzy models: membership functions, premise variables, rule bases, blending.

The normalized firing strengths follow thesis eq. (1.2)/(2.3):

    omega_i(z) = prod_j N_ij(z_j),      mu_i(z) = omega_i(z) / sum_k omega_k(z),

so that mu_i >= 0 and sum_i mu_i = 1 wherever sum_k omega_k > 0.  Everything here is
vectorized over a batch of states ``x`` of shape ``(N, n)`` (a single state ``(n,)`` works too).

Outside the declared premise range
----------------------------------
A *shoulder* set (``Triangular(None, c, r)`` / ``Triangular(l, c, None)`` and the
trapezoidal equivalents) holds its edge value 1 beyond its shoulder, so a partition that ends in
shoulders covers the whole real line: beyond the outermost centre only the outermost set fires.
A ``SectorWeight`` (sector-nonlinearity weight, thesis Sec. 2.5.2: N1 = (x1 - x1_min)/(x1_max -
x1_min)) holds its edge value 0 or 1 outside ``[f_min, f_max]``; there the T-S model no longer
represents the plant exactly, which is why every model also carries its operating domain.  If at
some state no rule fires at all (possible only with non-shoulder sets), ``firing_strengths``
raises ``ValueError`` naming the state instead of dividing by zero.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import product
from typing import Callable, Mapping, Sequence

import numpy as np

__all__ = [
    "Triangular",
    "Trapezoidal",
    "SectorWeight",
    "Premise",
    "RuleBase",
    "grid_rules",
    "TRANSFORMS",
    "membership_from_dict",
]


def _as_float(name: str, value) -> float | None:
    if value is None:
        return None
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite or None (shoulder), got {value!r}")
    return v


@dataclass(frozen=True)
class Trapezoidal:
    """Trapezoidal fuzzy set rising on [a, b], equal to 1 on [b, c], falling on [c, d].

    ``a=None`` makes a left shoulder (1 for every z <= c), ``d=None`` a right shoulder
    (1 for every z >= b).  Requires a <= b <= c <= d for the given corners.
    """

    a: float | None
    b: float
    c: float
    d: float | None
    kind = "trapezoidal"

    def __post_init__(self):
        a, b, c, d = (_as_float(k, getattr(self, k)) for k in "abcd")
        if b is None or c is None:
            raise ValueError("trapezoidal set: the plateau corners b and c must be numbers")
        corners = [v for v in (a, b, c, d) if v is not None]
        if any(x > y for x, y in zip(corners, corners[1:])):
            raise ValueError(f"trapezoidal set needs a <= b <= c <= d, got {(a, b, c, d)}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "d", d)

    def __call__(self, z: np.ndarray) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        out = np.ones_like(z)
        if self.a is not None:
            if self.b > self.a:
                out = np.minimum(out, (z - self.a) / (self.b - self.a))
            else:
                out = np.where(z < self.a, 0.0, out)
        if self.d is not None:
            if self.d > self.c:
                out = np.minimum(out, (self.d - z) / (self.d - self.c))
            else:
                out = np.where(z > self.d, 0.0, out)
        return np.clip(out, 0.0, 1.0)

    def scalar(self, z: float) -> float:
        """Membership of one float (pure Python: the policy's per-step fast path)."""
        out = 1.0
        if self.a is not None:
            if z < self.a:
                return 0.0
            if z < self.b:
                out = (z - self.a) / (self.b - self.a)
        if self.d is not None:
            if z > self.d:
                return 0.0
            if z > self.c:
                out = min(out, (self.d - z) / (self.d - self.c))
        return out

    def support(self) -> tuple[float, float]:
        """Open interval outside which the membership is 0."""
        return (-math.inf if self.a is None else self.a, math.inf if self.d is None else self.d)

    def to_dict(self) -> dict:
        return {"type": self.kind, "params": [self.a, self.b, self.c, self.d]}


@dataclass(frozen=True)
class Triangular:
    """Triangular fuzzy set with feet ``left``, ``right`` and peak ``center``.

    ``left=None`` gives a left shoulder (1 for z <= center), ``right=None`` a right shoulder.
    """

    left: float | None
    center: float
    right: float | None
    kind = "triangular"

    def __post_init__(self):
        l, c, r = (_as_float(k, getattr(self, k)) for k in ("left", "center", "right"))
        if c is None:
            raise ValueError("triangular set: center must be a number")
        if (l is not None and l >= c) or (r is not None and r <= c):
            raise ValueError(f"triangular set needs left < center < right, got {(l, c, r)}")
        object.__setattr__(self, "left", l)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "right", r)

    def __call__(self, z: np.ndarray) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        out = np.ones_like(z)
        if self.left is not None:
            out = np.minimum(out, (z - self.left) / (self.center - self.left))
        if self.right is not None:
            out = np.minimum(out, (self.right - z) / (self.right - self.center))
        return np.clip(out, 0.0, 1.0)

    def scalar(self, z: float) -> float:
        """Membership of one float (pure Python: the policy's per-step fast path)."""
        if z <= self.center:
            if self.left is None:
                return 1.0
            return 0.0 if z <= self.left else (z - self.left) / (self.center - self.left)
        if self.right is None:
            return 1.0
        return 0.0 if z >= self.right else (self.right - z) / (self.right - self.center)

    def support(self) -> tuple[float, float]:
        """Open interval outside which the membership is 0."""
        return (-math.inf if self.left is None else self.left, math.inf if self.right is None else self.right)

    def to_dict(self) -> dict:
        return {"type": self.kind, "params": [self.left, self.center, self.right]}


@dataclass(frozen=True)
class SectorWeight:
    """Sector-nonlinearity weight w = (f - f_min) / (f_max - f_min) (thesis Sec. 2.5.2).

    ``complement=True`` gives 1 - w.  Outside [f_min, f_max] the weight holds its edge value.
    """

    f_min: float
    f_max: float
    complement: bool = False
    kind = "sector"

    def __post_init__(self):
        lo, hi = _as_float("f_min", self.f_min), _as_float("f_max", self.f_max)
        if lo is None or hi is None or not hi > lo:
            raise ValueError(f"sector weight needs f_min < f_max, got {(self.f_min, self.f_max)}")
        object.__setattr__(self, "f_min", lo)
        object.__setattr__(self, "f_max", hi)
        object.__setattr__(self, "complement", bool(self.complement))

    def __call__(self, z: np.ndarray) -> np.ndarray:
        w = np.clip((np.asarray(z, dtype=float) - self.f_min) / (self.f_max - self.f_min), 0.0, 1.0)
        return 1.0 - w if self.complement else w

    def scalar(self, z: float) -> float:
        """Membership of one float (pure Python: the policy's per-step fast path)."""
        w = min(1.0, max(0.0, (z - self.f_min) / (self.f_max - self.f_min)))
        return 1.0 - w if self.complement else w

    def support(self) -> tuple[float, float]:
        """Open interval outside which the weight is 0."""
        return (-math.inf, self.f_max) if self.complement else (self.f_min, math.inf)

    def to_dict(self) -> dict:
        return {"type": self.kind, "params": [self.f_min, self.f_max, self.complement]}


_SET_TYPES = {"triangular": Triangular, "trapezoidal": Trapezoidal, "sector": SectorWeight}


def membership_from_dict(d: Mapping) -> Triangular | Trapezoidal | SectorWeight:
    """Rebuild a membership function from its ``to_dict()`` form."""
    kind = d.get("type")
    if kind not in _SET_TYPES:
        raise ValueError(f"unknown membership type {kind!r}; expected one of {sorted(_SET_TYPES)}")
    return _SET_TYPES[kind](*d["params"])


def _sinc(x: np.ndarray) -> np.ndarray:
    # sin(x)/x with the removable singularity at 0 (np.sinc is sin(pi x)/(pi x)).
    return np.sinc(np.asarray(x) / np.pi)


#: Named premise transforms z = T(x_k); the names are what the model file format stores.
TRANSFORMS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "identity": lambda v: v,
    "abs": np.abs,
    "square": np.square,
    "sin": np.sin,
    "cos": np.cos,
    "sinc": _sinc,  # sin(x)/x, 1 at x = 0
}

#: The same transforms on one float (used by the per-step fast path of the policies).
SCALAR_TRANSFORMS: dict[str, Callable[[float], float]] = {
    "identity": lambda v: v,
    "abs": abs,
    "square": lambda v: v * v,
    "sin": math.sin,
    "cos": math.cos,
    "sinc": lambda v: math.sin(v) / v if v != 0.0 else 1.0,
}


@dataclass(frozen=True)
class Premise:
    """Premise variable z = transform(x[state]) with its fuzzy sets (name -> membership).

    ``domain`` is the declared premise range (documentation and validation of sets only).
    """

    name: str
    state: int
    sets: Mapping[str, Triangular | Trapezoidal | SectorWeight]
    transform: str = "identity"
    domain: tuple[float, float] | None = None

    def __post_init__(self):
        if self.transform not in TRANSFORMS:
            raise ValueError(
                f"premise {self.name!r}: unknown transform {self.transform!r}; "
                f"expected one of {sorted(TRANSFORMS)}")
        if int(self.state) != self.state or self.state < 0:
            raise ValueError(f"premise {self.name!r}: state index must be a non-negative int, "
                             f"got {self.state!r}")
        if not self.sets:
            raise ValueError(f"premise {self.name!r} has no fuzzy sets")
        object.__setattr__(self, "sets", dict(self.sets))
        seen: dict = {}
        for sname, mf in self.sets.items():
            if mf in seen:
                raise ValueError(f"premise {self.name!r}: fuzzy sets {seen[mf]!r} and {sname!r} are identical "
                                 f"({mf.to_dict()}); give each set its own parameters or merge them")
            seen[mf] = sname
        if self.domain is not None:
            lo, hi = map(float, self.domain)
            if not hi > lo:
                raise ValueError(f"premise {self.name!r}: domain must have lo < hi, got {self.domain}")
            object.__setattr__(self, "domain", (lo, hi))

    def value(self, x: np.ndarray) -> np.ndarray:
        """Premise value for a batch of states ``(N, n)``: shape ``(N,)``."""
        return TRANSFORMS[self.transform](x[:, self.state])

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "state": int(self.state),
            "transform": self.transform,
            "domain": None if self.domain is None else list(self.domain),
            "sets": {k: v.to_dict() for k, v in self.sets.items()},
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> "Premise":
        return cls(
            name=d["name"], state=int(d["state"]), transform=d.get("transform", "identity"),
            domain=None if d.get("domain") is None else tuple(d["domain"]),
            sets={k: membership_from_dict(v) for k, v in d["sets"].items()})


def grid_rules(premises: Sequence[Premise]) -> list[dict[str, str]]:
    """All combinations of the premises' sets, first premise slowest (e.g. 3 x 3 = 9 rules).

    The order matches thesis Sec. 3.5.1: rule 1 = (x1 about -pi/2, x3 about -pi/2),
    rule 2 = (-pi/2, 0), ..., rule 9 = (pi/2, pi/2) when the sets are listed in that order.
    """
    names = [p.name for p in premises]
    return [dict(zip(names, combo)) for combo in product(*(list(p.sets) for p in premises))]


@dataclass(frozen=True)
class RuleBase:
    """Premise variables plus the antecedent of every rule.

    ``rules[i]`` maps premise name -> set name; a premise missing from a rule is a
    "don't care" (factor 1), as in the TORA rules of thesis Sec. 2.5.3 where rules 1-2 test
    only y1.
    """

    premises: tuple[Premise, ...]
    rules: tuple[Mapping[str, str], ...] | None = None  # None: the grid of all set combinations

    def __post_init__(self):
        premises = tuple(self.premises)
        by_name = {p.name: p for p in premises}
        if len(by_name) != len(premises):
            raise ValueError("premise names must be unique")
        rules = tuple(dict(r) for r in (grid_rules(premises) if self.rules is None else self.rules))
        if not rules:
            raise ValueError("a rule base needs at least one rule")
        seen: dict[frozenset, int] = {}
        for i, rule in enumerate(rules, start=1):
            if not rule and len(rules) > 1:
                raise ValueError(f"rule {i} has an empty antecedent but the base has several rules")
            for pname, sname in rule.items():
                if pname not in by_name:
                    raise ValueError(f"rule {i}: unknown premise {pname!r}")
                if sname not in by_name[pname].sets:
                    raise ValueError(f"rule {i}: premise {pname!r} has no set {sname!r} "
                                     f"(has {sorted(by_name[pname].sets)})")
            # the same antecedent twice weighs its region double in mu (eq. 2.3) and, with other
            # consequents, makes the model two models at once: refused, naming both
            key = frozenset(rule.items())
            if key in seen:
                ante = " and ".join(f"{p} is {s}" for p, s in rule.items())
                raise ValueError(f"rules {seen[key]} and {i} have the same antecedent (IF {ante}): each "
                                 "combination of sets may appear in one rule only")
            seen[key] = i
        object.__setattr__(self, "premises", premises)
        object.__setattr__(self, "rules", rules)
        # Precompiled evaluation plan: for each premise, the (rule index, set) pairs it feeds.
        plan = []
        for p in premises:
            users = [(i, p.sets[r[p.name]]) for i, r in enumerate(rules) if p.name in r]
            plan.append((p, users))
        object.__setattr__(self, "_plan", tuple(plan))
        # Scalar plan: (state index, scalar transform, distinct sets, rule -> set slot per premise).
        splan = []
        for p, users in plan:
            sets = list(dict.fromkeys(mf for _, mf in users))
            slot = {id(mf): k for k, mf in enumerate(sets)}
            splan.append((p.state, SCALAR_TRANSFORMS[p.transform], tuple(mf.scalar for mf in sets),
                          tuple((i, slot[id(mf)]) for i, mf in users)))
        object.__setattr__(self, "_splan", tuple(splan))

    @property
    def n_rules(self) -> int:
        return len(self.rules)

    @property
    def max_state_index(self) -> int:
        return max((p.state for p in self.premises), default=-1)

    def firing_strengths(self, x: np.ndarray) -> np.ndarray:
        """Unnormalized omega_i(z(x)) = prod_j N_ij(z_j) (eq. 2.3): shape ``(N, r)``."""
        x2 = np.atleast_2d(np.asarray(x, dtype=float))
        w = np.ones((x2.shape[0], self.n_rules))
        for p, users in self._plan:
            z = p.value(x2)
            cache: dict[int, np.ndarray] = {}
            for i, mf in users:
                key = id(mf)
                if key not in cache:
                    cache[key] = mf(z)
                w[:, i] *= cache[key]
        return w

    def memberships(self, x: np.ndarray) -> np.ndarray:
        """Normalized mu_i(z(x)) (eq. 1.2/2.3): shape ``(N, r)``, or ``(r,)`` for one state."""
        x = np.asarray(x, dtype=float)
        w = self.firing_strengths(x)
        total = w.sum(axis=1, keepdims=True)
        bad = ~(total[:, 0] > 0)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"no rule fires at state {np.atleast_2d(x)[k].tolist()} (sum of firing strengths "
                f"is {total[k, 0]!r}); the state is outside the rule base's support")
        mu = w / total
        return mu[0] if x.ndim == 1 else mu

    def coactive_pairs(self) -> frozenset[tuple[int, int]]:
        """Pairs (i, j), i < j, of rules that can fire at the same state.

        Two rules can only be active together if, for every premise both test, the supports of
        their sets overlap; pairs that never fire together have mu_i mu_j = 0 everywhere and drop
        out of double-sum conditions (Tanaka & Wang: "for i < j with h_i and h_j overlapping").
        Premises are treated as independent, which can only keep extra pairs (conservative).
        """
        pairs = set()
        by_name = {p.name: p for p in self.premises}
        for i in range(self.n_rules):
            for j in range(i + 1, self.n_rules):
                ok = True
                for pname in set(self.rules[i]) & set(self.rules[j]):
                    sets = by_name[pname].sets
                    (lo1, hi1), (lo2, hi2) = sets[self.rules[i][pname]].support(), sets[self.rules[j][pname]].support()
                    if not max(lo1, lo2) < min(hi1, hi2):
                        ok = False
                        break
                if ok:
                    pairs.add((i, j))
        return frozenset(pairs)

    def memberships_one(self, x: Sequence[float]) -> list[float]:
        """mu(x) for a single state as a Python list: the allocation-light per-step path.

        Same values as ``memberships`` (tested); used by the observer policy and the lqr-ff baseline
        (the PDC policies evaluate their batched law, ``controllers.pdc_law``, with one row).
        """
        w = [1.0] * len(self.rules)
        for k, tf, fns, users in self._splan:
            z = tf(float(x[k]))
            vals = [f(z) for f in fns]
            for i, slot in users:
                w[i] *= vals[slot]
        total = math.fsum(w)
        if not total > 0.0:
            raise ValueError(f"no rule fires at state {list(map(float, x))}; "
                             "the state is outside the rule base's support")
        return [v / total for v in w]

    def to_dict(self) -> dict:
        return {"premises": [p.to_dict() for p in self.premises],
                "rules": [dict(r) for r in self.rules]}

    @classmethod
    def from_dict(cls, d: Mapping) -> "RuleBase":
        return cls(premises=tuple(Premise.from_dict(p) for p in d["premises"]),
                   rules=tuple(dict(r) for r in d["rules"]))
