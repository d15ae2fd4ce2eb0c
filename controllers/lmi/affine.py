"""Affine matrix expressions over scalar decision variables, in plain numpy.

An ``Affine`` of shape S is  E = sum_t  c_t * (coefficient tensor_t contracted with x_v),
stored as a dict ``terms[(parameter, variable)] -> C`` with C of shape (size(variable),) + S:
E = sum over terms of  p * sum_k x_v[k] C[k]  where p is the parameter's current value (1 when
the key has no parameter) and x_v the flat vector of the variable's free entries (the constant
part uses the pseudo-variable ``None`` with one entry equal to 1).

Variables are matrices (``Variable``), symmetric matrices (free entries: the lower triangle) or
scalars; ``Parameter`` is a scalar whose value a loop changes between solves (it multiplies
constants or variables, never another parameter).  Supported: numpy arrays and numbers on either
side of ``+ - * @`` (elementwise ``*`` with broadcasting, as in numpy), ``/`` by a number,
``.T``, ``-``, indexing/slicing, ``trace``, python ``sum``, and ``.value`` (evaluated at the
variables' and parameters' current values).  ``ndarray @ expr`` works because
``__array_ufunc__ = None`` makes numpy hand the operation to ``Affine.__rmatmul__``.
"""
from __future__ import annotations

import itertools
from numbers import Number

import numpy as np

__all__ = ["Affine", "Variable", "Parameter", "trace", "as_affine"]

_ids = itertools.count()


def _num(x) -> bool:
    return isinstance(x, Number) or (isinstance(x, np.ndarray) and x.ndim == 0)


class Affine:
    """Affine expression (see module docstring)."""

    __array_ufunc__ = None
    __array_priority__ = 1000

    def __init__(self, shape, terms):
        self.shape = tuple(shape)
        self.terms = terms            # {(param | None, var | None): ndarray (k,) + shape}

    # ------------------------------------------------------------ basics
    @property
    def ndim(self) -> int:
        return len(self.shape)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape)) if self.shape else 1

    @property
    def variables(self):
        return {v for (_, v) in self.terms if v is not None}

    @property
    def parameters(self):
        return {p for (p, _) in self.terms if p is not None}

    def is_constant(self) -> bool:
        return all(v is None and p is None for (p, v) in self.terms)

    def __repr__(self):
        names = sorted(v._name for v in self.variables)
        return f"Affine(shape={self.shape}, variables={names})"

    @property
    def value(self):
        out = np.zeros(self.shape)
        for (p, v), C in self.terms.items():
            pv = 1.0 if p is None else p._get()
            if v is None:
                out = out + pv * C[0]
            else:
                x = v._flat_value()
                if x is None:
                    return None
                out = out + pv * np.tensordot(x, C, axes=(0, 0))
        return out if self.shape else float(out)

    # ------------------------------------------------------- arithmetic
    def _map(self, f, shape=None):
        terms = {k: f(C) for k, C in self.terms.items()}
        if shape is None:
            shape = next(iter(terms.values())).shape[1:] if terms else self.shape
        return Affine(shape, terms)

    def __add__(self, other):
        other = as_affine(other)
        shape = np.broadcast_shapes(self.shape, other.shape)
        terms = {}
        for src in (self, other):
            for k, C in src.terms.items():
                Cb = _bcast(C, shape)
                terms[k] = terms[k] + Cb if k in terms else Cb
        return Affine(shape, terms)

    __radd__ = __add__

    def __neg__(self):
        return self._map(lambda C: -C, self.shape)

    def __pos__(self):
        return self

    def __sub__(self, other):
        return self + (-as_affine(other))

    def __rsub__(self, other):
        return as_affine(other) + (-self)

    def __mul__(self, other):
        if isinstance(other, Affine):
            if other.is_constant():
                other = other.value if other.shape else other.value
            elif self.is_constant():
                return other * self.value
            else:
                return _product(self, other)
        other = np.asarray(other, dtype=float)
        shape = np.broadcast_shapes(self.shape, other.shape)
        return Affine(shape, {k: _bcast(C, shape) * other for k, C in self.terms.items()})

    __rmul__ = __mul__

    def __truediv__(self, other):
        if not _num(other):
            raise TypeError("an affine expression can only be divided by a number")
        return self * (1.0 / float(other))

    def __matmul__(self, other):
        if isinstance(other, Affine):
            if other.is_constant():
                other = other.value
            elif self.is_constant():
                return self.value @ other
            else:
                raise TypeError("product of two affine expressions with variables is not affine")
        M = np.asarray(other, dtype=float)
        if self.ndim != 2 or M.ndim != 2:
            raise ValueError(f"@ needs 2-D operands, got shapes {self.shape} and {M.shape}")
        if self.shape[1] != M.shape[0]:
            raise ValueError(f"matmul shapes {self.shape} @ {M.shape} do not match")
        return Affine((self.shape[0], M.shape[1]), {k: C @ M for k, C in self.terms.items()})

    def __rmatmul__(self, other):
        M = np.asarray(other, dtype=float)
        if self.ndim != 2 or M.ndim != 2:
            raise ValueError(f"@ needs 2-D operands, got shapes {M.shape} and {self.shape}")
        if M.shape[1] != self.shape[0]:
            raise ValueError(f"matmul shapes {M.shape} @ {self.shape} do not match")
        return Affine((M.shape[0], self.shape[1]), {k: M @ C for k, C in self.terms.items()})

    @property
    def T(self):
        if self.ndim < 2:
            return self
        return self._map(lambda C: np.swapaxes(C, 1, 2), (self.shape[1], self.shape[0]))

    def __getitem__(self, key):
        if not isinstance(key, tuple):
            key = (key,)
        idx = (slice(None),) + key
        terms = {k: C[idx] for k, C in self.terms.items()}
        shape = np.zeros(self.shape)[key].shape
        return Affine(shape, terms)

    def reshape(self, shape):
        shape = tuple(shape)
        return self._map(lambda C: C.reshape((C.shape[0],) + shape), shape)

    def trace(self):
        return trace(self)

    def sum(self):
        return Affine((), {k: C.reshape(C.shape[0], -1).sum(axis=1) for k, C in self.terms.items()})


class _Leaf(Affine):
    """A named leaf of the expression tree (variable or parameter): hashed and compared by identity,
    so it can key coefficient dictionaries."""

    def __hash__(self):
        return self._id

    def __eq__(self, other):
        return self is other

    def name(self) -> str:
        return self._name


class Variable(_Leaf):
    """A decision variable: matrix (m, n), symmetric n x n, or scalar (shape ())."""

    def __init__(self, name: str, shape, symmetric: bool = False):
        shape = tuple(shape)
        self._name, self.symmetric, self._value, self._id = name, symmetric, None, next(_ids)
        if symmetric:
            n = shape[0]
            if shape != (n, n):
                raise ValueError(f"symmetric variable {name!r} must be square, got {shape}")
            rows, cols = np.tril_indices(n)
            C = np.zeros((rows.size, n, n))
            k = np.arange(rows.size)
            C[k, rows, cols] = 1.0
            C[k, cols, rows] = 1.0
            self._tril = (rows, cols)
        else:
            k = int(np.prod(shape)) if shape else 1
            C = np.eye(k).reshape((k,) + shape)
        self.nfree = C.shape[0]
        super().__init__(shape, {(None, self): C})

    def __repr__(self):
        return f"Variable({self._name!r}, shape={self.shape}{', symmetric' if self.symmetric else ''})"

    @property
    def value(self):
        return self._value

    @value.setter
    def value(self, v):
        if v is None:
            self._value = None
            return
        v = np.asarray(v, dtype=float)
        if self.shape == ():
            self._value = np.float64(v.reshape(()))
        else:
            self._value = v.reshape(self.shape)

    def _flat_value(self):
        if self._value is None:
            return None
        v = np.asarray(self._value, dtype=float)
        if self.symmetric:
            V = 0.5 * (v + v.T)
            return V[self._tril]
        return v.reshape(-1)

    def _from_flat(self, x):
        x = np.asarray(x, dtype=float)
        if self.symmetric:
            n = self.shape[0]
            V = np.zeros((n, n))
            V[self._tril] = x
            V[self._tril[1], self._tril[0]] = x
            return V
        if self.shape == ():
            return np.float64(x[0])
        return x.reshape(self.shape)


class Parameter(_Leaf):
    """A scalar whose value is set before each solve (e.g. the decay rate of a bisection)."""

    def __init__(self, name: str, value: float | None = None):
        self._name, self._value, self._id = name, value, next(_ids)
        super().__init__((), {(self, None): np.ones(1)})

    def __repr__(self):
        return f"Parameter({self._name!r}, value={self._value})"

    @property
    def value(self):
        return self._value

    @value.setter
    def value(self, v):
        self._value = None if v is None else float(v)

    def _get(self) -> float:
        if self._value is None:
            raise ValueError(f"parameter {self._name!r} has no value; set .value before solving")
        return self._value


def _bcast(C, shape):
    """Broadcast a coefficient tensor (k,) + s to (k,) + shape (numpy rules on the trailing s)."""
    s = C.shape[1:]
    if s == tuple(shape):
        return C
    C = C.reshape((C.shape[0],) + (1,) * (len(shape) - len(s)) + s)
    return np.broadcast_to(C, (C.shape[0],) + tuple(shape))


def _product(a: Affine, b: Affine) -> Affine:
    """a * b where one factor depends on parameters only (no variables) and the other on no
    parameters: stays affine in the variables."""
    if a.variables:
        a, b = b, a
    if a.variables:
        raise TypeError("product of two affine expressions with variables is not affine")
    if b.parameters:
        raise TypeError("a parameter may not multiply an expression that already holds a parameter")
    shape = np.broadcast_shapes(a.shape, b.shape)
    terms = {}
    for (pa, _), Ca in a.terms.items():          # Ca: (1,) + a.shape
        for (_, vb), Cb in b.terms.items():
            key = (pa, vb)
            T = _bcast(Cb, shape) * _bcast(Ca, shape)[0]
            terms[key] = terms[key] + T if key in terms else T
    return Affine(shape, terms)


def as_affine(x) -> Affine:
    """Numbers and arrays as constant expressions (an Affine is returned unchanged)."""
    if isinstance(x, Affine):
        return x
    a = np.asarray(x, dtype=float)
    return Affine(a.shape, {(None, None): a[None]})


def trace(E) -> Affine:
    """trace of a square expression (a scalar expression)."""
    E = as_affine(E)
    if E.ndim != 2 or E.shape[0] != E.shape[1]:
        raise ValueError(f"trace needs a square matrix, got shape {E.shape}")
    return Affine((), {k: np.trace(C, axis1=1, axis2=2) for k, C in E.terms.items()})
