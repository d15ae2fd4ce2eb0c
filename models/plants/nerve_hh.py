"""Hodgkin-Huxley nerve fibre of seed 002 (Chang & Chen, IEEE TFS 2010), eq. (38)-(40), and its
finite-difference fuzzy-spatial model (Sec. III, eq. (9)-(16), Theorem 1).

PDE (38)-(39), units as printed (time in ms, voltage in mV, current density in uA/cm^2, x in
the fibre's length unit, domain x in [0, 1]; the rate functions are per ms, so the model is not
converted to SI)::

    c_m y_t = kappa_m y_xx + f(y) + g(x) I_inj(t) + g_d(x) d(t),     z(t) = h(x) y + D_n n(t)
    f(y) = g_K phi_n^4 (V_K - y) + g_Na phi_m^3 phi_h (V_Na - y) + g_m (V_leak - y)
    phi_a = alpha_a(y) / (alpha_a(y) + beta_a(y)),  a in {n, m, h}

with the alpha/beta of Hodgkin and Huxley as printed, kappa_m = 0.336, c_m = 1, g_K = 36,
g_Na = 120, g_m = 0.3, V_K = -12, V_Na = 115, V_leak = 10.613, Neumann boundaries y_x = 0 at
x = 0, 1; sensors h at x = 0.2, 0.4, 0.6, 0.8, actuators g at 0.1, 0.3, 0.5, 0.7, 0.9, disturbance
g_d at 0.5, D_n = [0, 1, 0, 1]^T.  Reference model (40): y_R,t = 0.5 y_R,xx - y_R + g_R(x) r(t),
g_R = [200 delta(x - 0.3), 200 delta(x - 0.7)], r(t) = exp(-0.5 (t - 5)^2) + exp(-0.5 (t - 15)^2)
(the same r drives both columns).

Grid (Sec. III).  Neumann: N nodes x_k = k dx, k = 0..N-1, dx = 1/(N - 1) (N = 10 gives the
seed's dx = 0.1111), ghost nodes y_-1 = y_1, y_N = y_(N-2) (central difference of y_x = 0), so
row 0 of the Laplacian is 2 (y_1 - y_0)/dx^2.  Dirichlet: N interior nodes x_k = k dx,
k = 1..N, dx = 1/(N + 1), y = 0 on the boundary.

Influence functions.  The seed writes g_i delta(x - p_i) = g_i at x = p_i (eq. (1), B_j = g_i at the
node, eq. (10)): an indicator of one grid cell, not a Dirac mass.  Its actuator, sensor and
disturbance points do not sit on the grid of dx = 1/9 (0.5 lies half-way between nodes 4 and 5).
The code reads the influence of a point p as a patch of width ``patch`` (default 1/9, the seed's
cell) centred at p: node k gets g |cell_k intersect patch| / |cell_k|, which equals the seed's g when p is a
node and the patch one cell, and does not change with a finer simulation grid.  Sensors read the
linear interpolation of y at q (delta(x - q) y = y(q)).  Points outside [0, 1] are a ValueError.

Fuzzy model (7), Theorem 1.  Two rules with trapezoidal (ramp) memberships on y in [-5, 30]
(operating points -5 and 30): mu_1 = (30 - y)/35, mu_2 = 1 - mu_1, clipped to [0, 1] outside.
A_i is the secant f(y_i)/y_i at the operating point: A_1 = f(-5)/(-5) = -0.80886, as printed
(-0.8089).  The same rule at y = 30 gives f(30)/30 = -11.901; the printed A_2 = -2.6473 is the
secant at y = 9.665, not at 30, and no reading of the printed f reproduces it.  The printed
sigma = 1.67e-2 cannot hold with the printed A_1, A_2 either: at y = 30 any convex combination of
A_1, A_2 times y misses f(30) by at least |f(30)/30 - A_2| = 9.25 |y| (``approximation_bound``
computes the bound for any A_i).  f(0) = 4.2e-3 (V_leak rounded), so eq. (1)'s f(0, 0) = 0 holds
to that offset, which ``approximation_bound`` reports separately.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .common import OdePlant

__all__ = ["NerveHHParams", "NerveHH", "ionic_current", "gates", "grid", "laplacian", "patch_influence",
           "point_sampling", "ramp_memberships", "secant_models", "approximation_bound",
           "truncation_check", "SpatialModel", "spatial_model", "reference_input", "rate_functions"]


# ------------------------------------------------------------------ Hodgkin-Huxley rate functions
def _vtrap(a, x):
    """a x / (exp(x / 10) - 1) with its removable singularity at x = 0 (value 10 a)."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-6
    xs = np.where(small, 1.0, x)
    return np.where(small, 10.0 * a * (1 - x / 20.0), a * xs / np.expm1(xs / 10.0))


def rate_functions(y):
    """(alpha_n, beta_n, alpha_m, beta_m, alpha_h, beta_h)(y) as printed below eq. (39) [1/ms]."""
    y = np.asarray(y, dtype=float)
    an = _vtrap(0.01, 10.0 - y)
    bn = 0.125 * np.exp(-y / 80.0)
    am = _vtrap(0.1, 25.0 - y)
    bm = 4.0 * np.exp(-y / 18.0)
    ah = 0.07 * np.exp(-y / 20.0)
    bh = 1.0 / (np.exp((30.0 - y) / 10.0) + 1.0)
    return an, bn, am, bm, ah, bh


def gates(y):
    """Steady-state gating (phi_n, phi_m, phi_h)(y) = alpha / (alpha + beta)."""
    an, bn, am, bm, ah, bh = rate_functions(y)
    return an / (an + bn), am / (am + bm), ah / (ah + bh)


@dataclasses.dataclass(frozen=True)
class NerveHHParams:
    """Seed 002 Sec. V constants (units as printed: ms, mV, uA/cm^2, mS/cm^2, uF/cm^2)."""

    kappa_m: float = 0.336
    c_m: float = 1.0
    g_K: float = 36.0
    g_Na: float = 120.0
    g_m: float = 0.3
    V_K: float = -12.0
    V_Na: float = 115.0
    V_leak: float = 10.613
    n_grid: int = 10                       # nodes N (Neumann: with the boundary nodes)
    boundary: str = "neumann"
    sensors: tuple = (0.2, 0.4, 0.6, 0.8)
    actuators: tuple = (0.1, 0.3, 0.5, 0.7, 0.9)
    disturbance: tuple = (0.5,)
    noise_map: tuple = (0.0, 1.0, 0.0, 1.0)   # D_n
    patch: float = 1.0 / 9.0               # width of a point influence (the seed's cell)
    u_max: float = 1.0e3                   # injected-current bound, uA/cm^2 (the seed gives none)
    y_range: tuple = (-5.0, 30.0)          # fuzzy operating range (Sec. V)


def ionic_current(y, p: NerveHHParams = NerveHHParams()):
    """f(y) of eq. (38) with steady-state gates [uA/cm^2]."""
    y = np.asarray(y, dtype=float)
    n, m, h = gates(y)
    return p.g_K * n ** 4 * (p.V_K - y) + p.g_Na * m ** 3 * h * (p.V_Na - y) + p.g_m * (p.V_leak - y)


# ------------------------------------------------------------------------------------- the grid
def grid(n_grid: int, boundary: str = "neumann", length: float = 1.0) -> tuple[np.ndarray, float]:
    """Node positions and dx (module docstring)."""
    if boundary not in ("neumann", "dirichlet"):
        raise ValueError(f"boundary must be 'neumann' or 'dirichlet', got {boundary!r}")
    if int(n_grid) != n_grid or n_grid < 3:
        raise ValueError(f"the grid needs at least 3 nodes, got n_grid={n_grid!r}")
    n_grid = int(n_grid)
    if boundary == "neumann":
        dx = length / (n_grid - 1)
        return np.arange(n_grid) * dx, dx
    dx = length / (n_grid + 1)
    return np.arange(1, n_grid + 1) * dx, dx


def laplacian(n_grid: int, boundary: str = "neumann", length: float = 1.0) -> np.ndarray:
    """Central-difference y_xx (eq. (9)) with the boundary rows of the module docstring."""
    x, dx = grid(n_grid, boundary, length)
    N = len(x)
    T = (np.diag(-2.0 * np.ones(N)) + np.diag(np.ones(N - 1), 1) + np.diag(np.ones(N - 1), -1))
    if boundary == "neumann":
        T[0, 1] = 2.0
        T[-1, -2] = 2.0
    return T / dx ** 2


def _check_points(points, name: str, length: float = 1.0) -> np.ndarray:
    pts = np.atleast_1d(np.asarray(points, dtype=float))
    bad = [float(v) for v in pts if not (0.0 <= v <= length) or not math.isfinite(v)]
    if bad:
        raise ValueError(f"{name} at x = {bad} lie outside the fibre [0, {length}]")
    return pts


def patch_influence(points, n_grid: int, boundary: str = "neumann", *, gain=1.0, patch: float = 1.0 / 9.0,
                    name: str = "influence points") -> np.ndarray:
    """(N, len(points)) matrix: column i = gain_i |cell_k intersect [p_i - patch/2, p_i + patch/2]| / |cell_k|."""
    pts = _check_points(points, name)
    if not patch > 0:
        raise ValueError(f"patch width must be positive, got {patch!r}")
    x, dx = grid(n_grid, boundary)
    lo_c = np.maximum(x - dx / 2, 0.0)
    hi_c = np.minimum(x + dx / 2, 1.0)
    g = np.broadcast_to(np.asarray(gain, dtype=float), pts.shape)
    B = np.zeros((len(x), len(pts)))
    width = hi_c - lo_c            # dx inside, dx/2 for the Neumann boundary nodes (their half cells)
    for i, p in enumerate(pts):
        a, b = max(p - patch / 2, 0.0), min(p + patch / 2, 1.0)
        B[:, i] = g[i] * np.clip(np.minimum(hi_c, b) - np.maximum(lo_c, a), 0.0, None) / width
    # Dirichlet: the half cells next to the fixed boundary values carry no state; what falls there is lost
    return B


def point_sampling(points, n_grid: int, boundary: str = "neumann", name: str = "sensors") -> np.ndarray:
    """(len(points), N) linear interpolation y(q) = sum_k w_k y_k (Dirichlet: zero at the ends)."""
    pts = _check_points(points, name)
    x, dx = grid(n_grid, boundary)
    if boundary == "dirichlet":
        xs = np.concatenate([[0.0], x, [1.0]])
    else:
        xs = x
    C = np.zeros((len(pts), len(xs)))
    for i, q in enumerate(pts):
        k = min(int(np.searchsorted(xs, q, side="right")) - 1, len(xs) - 2)
        w = (q - xs[k]) / (xs[k + 1] - xs[k])
        C[i, k] += 1 - w
        C[i, k + 1] += w
    return C[:, 1:-1] if boundary == "dirichlet" else C


def reference_input(t):
    """r(t) = exp(-0.5 (t - 5)^2) + exp(-0.5 (t - 15)^2) (Sec. V), both columns of g_R."""
    t = np.asarray(t, dtype=float)
    r = np.exp(-0.5 * (t - 5.0) ** 2) + np.exp(-0.5 * (t - 15.0) ** 2)
    return np.stack([r, r], axis=-1)


# ------------------------------------------------------------------------ fuzzy model (7)-(8)
def ramp_memberships(y, y_range=(-5.0, 30.0)) -> np.ndarray:
    """Trapezoidal (ramp) memberships of the two rules at operating points y_range: (..., 2)."""
    lo, hi = y_range
    w = np.clip((hi - np.asarray(y, dtype=float)) / (hi - lo), 0.0, 1.0)
    return np.stack([w, 1.0 - w], axis=-1)


def secant_models(p: NerveHHParams = NerveHHParams()) -> np.ndarray:
    """A_i = f(y_i) / (c_m y_i) at the operating points (A_1 = -0.8089 of Sec. V; see docstring)."""
    ys = np.asarray(p.y_range, dtype=float)
    return ionic_current(ys, p) / (p.c_m * ys)


def approximation_bound(A, p: NerveHHParams = NerveHHParams(), n: int = 20001, exclude: float = 0.5):
    """Theorem 1 on the operating range: sigma = max |eps(y)| / |y| with eps = f/c_m - sum mu_i A_i y,
    over |y| >= ``exclude`` (near 0 the offset f(0) dominates), and the offset |f(0)| / c_m.

    Returns {"sigma", "offset", "argmax_y"}."""
    A = np.asarray(A, dtype=float)
    y = np.linspace(p.y_range[0], p.y_range[1], n)
    y = y[np.abs(y) >= exclude]
    eps = ionic_current(y, p) / p.c_m - (ramp_memberships(y, p.y_range) @ A) * y
    ratio = np.abs(eps) / np.abs(y)
    k = int(np.argmax(ratio))
    return {"sigma": float(ratio[k]), "offset": float(abs(ionic_current(0.0, p)) / p.c_m),
            "argmax_y": float(y[k])}


def truncation_check(n_grid: int, boundary: str = "neumann", *, kappa: float = 0.336, modes: int = 5,
                     tol: float = 0.05) -> float:
    """Relative error of the finite-difference operator on the slowest ``modes`` spatial modes.

    For Neumann (Dirichlet) boundaries the modes cos(k pi x) (sin) have eigenvalues
    -kappa (k pi)^2 of kappa y_xx and -4 kappa sin^2(k pi dx / 2)/dx^2 on the grid; the relative
    error grows like (k pi dx)^2 / 12 (the O(dx^2) truncation of eq. (9)).  Returns the largest
    error over k = 1..modes; a grid whose error exceeds ``tol`` raises ValueError."""
    x, dx = grid(n_grid, boundary)
    if modes < 1 or modes > len(x) - 1:
        raise ValueError(f"modes must be in 1..{len(x) - 1} for this grid, got {modes!r}")
    k = np.arange(1, modes + 1)
    exact = kappa * (k * np.pi) ** 2
    fd = 4 * kappa * np.sin(k * np.pi * dx / 2) ** 2 / dx ** 2
    err = float(np.max(np.abs(fd - exact) / exact))
    if err > tol:
        raise ValueError(f"grid too coarse: n_grid={n_grid} (dx={dx:.4g}) misrepresents the {modes} slowest "
                         f"spatial modes by {err:.3g} > tol={tol} (finite-difference truncation O(dx^2))")
    return err


@dataclasses.dataclass
class SpatialModel:
    """Fuzzy-spatial state-space model (15)-(16) with n = 1 state per node.

    y' = sum_i mu_i(y) A_i y + T y + B u + B_d d + eps,   z = C y + D_n n
    (mu_i(y) = diag(mu_i(y_j)): node-wise memberships), reference (17): y_R' = A_R y_R + B_R r.
    """

    x: np.ndarray
    dx: float
    boundary: str
    A_local: np.ndarray       # (M,) scalar local models A_i (already divided by c_m)
    A_delay: np.ndarray       # (M,) delayed local models (zero for the nerve fibre)
    T: np.ndarray             # (N, N) kappa_m / c_m times the Laplacian
    B: np.ndarray             # (N, p)
    Bd: np.ndarray            # (N, p_d)
    C: np.ndarray             # (q, N)
    Dn: np.ndarray            # (q, n_n)
    A_R: np.ndarray           # (N, N) reference operator (I (x) A_R + T_R)
    B_R: np.ndarray           # (N, n_r)
    sigma: float
    sigma_tau: float
    y_range: tuple
    tau: float = 0.0

    @property
    def N(self) -> int:
        return len(self.x)

    def memberships(self, y) -> np.ndarray:
        """(N, M) node-wise memberships mu_i(y_j)."""
        return ramp_memberships(y, self.y_range)

    def drift(self, y) -> np.ndarray:
        """sum_i mu_i(y) A_i y + T y (the fuzzy model without inputs)."""
        y = np.asarray(y, dtype=float)
        return (self.memberships(y) @ self.A_local) * y + self.T @ y


def spatial_model(p: NerveHHParams = NerveHHParams(), *, A_local=None, check_modes: int | None = None,
                  tol: float = 0.05) -> SpatialModel:
    """The seed 002 example on the grid of ``p``: A_i (default ``secant_models``), sigma by Theorem 1,
    T, B, B_d, C, D_n, the reference (40).  ``check_modes``: refuse a grid too coarse for the
    truncation tolerance ``tol`` on that many slowest modes (``truncation_check``)."""
    if check_modes is not None:
        truncation_check(p.n_grid, p.boundary, kappa=p.kappa_m / p.c_m, modes=check_modes, tol=tol)
    x, dx = grid(p.n_grid, p.boundary)
    A = secant_models(p) if A_local is None else np.asarray(A_local, dtype=float)
    if A.shape != (2,):
        raise ValueError(f"the two-rule fibre model needs two local models, got {A.shape}")
    sig = approximation_bound(A, p)["sigma"]
    L = laplacian(p.n_grid, p.boundary)
    B = patch_influence(p.actuators, p.n_grid, p.boundary, patch=p.patch, name="actuators") / p.c_m
    Bd = patch_influence(p.disturbance, p.n_grid, p.boundary, patch=p.patch, name="disturbance") / p.c_m
    C = point_sampling(p.sensors, p.n_grid, p.boundary, name="sensors")
    Dn = np.asarray(p.noise_map, dtype=float).reshape(-1, 1)
    if Dn.shape[0] != C.shape[0]:
        raise ValueError(f"noise_map has {Dn.shape[0]} entries for {C.shape[0]} sensors")
    A_R = -np.eye(len(x)) + 0.5 * L
    B_R = patch_influence((0.3, 0.7), p.n_grid, p.boundary, gain=200.0, patch=p.patch, name="reference inputs")
    return SpatialModel(x=x, dx=dx, boundary=p.boundary, A_local=A, A_delay=np.zeros(2), T=p.kappa_m / p.c_m * L,
                        B=B, Bd=Bd, C=C, Dn=Dn, A_R=A_R, B_R=B_R, sigma=sig, sigma_tau=0.0, y_range=tuple(p.y_range))


# ------------------------------------------------------------------------------- ODE plant
class NerveHH(OdePlant):
    """Method of lines for eq. (38): y_k' = (kappa_m (T y)_k + f(y_k) + (B u)_k) / c_m on the grid of
    ``params`` (time in ms).  The disturbance g_d d enters through the env's disturbance spec."""

    name = "nerve_hh"
    input_units = ("uA/cm^2",) * 5
    params_type = NerveHHParams
    perturbable = ("kappa_m", "g_K", "g_Na", "g_m")
    default_physics_dt = 0.01
    default_control_dt = 0.05
    default_t_final = 30.0

    def __init__(self, params=None, **changes):
        super().__init__(params, **changes)
        p = self.params
        self.x_nodes, self.dx = grid(p.n_grid, p.boundary)
        self.T = laplacian(p.n_grid, p.boundary)
        self.B = patch_influence(p.actuators, p.n_grid, p.boundary, patch=p.patch, name="actuators")
        self.Bd = patch_influence(p.disturbance, p.n_grid, p.boundary, patch=p.patch, name="disturbance")
        self.C = point_sampling(p.sensors, p.n_grid, p.boundary, name="sensors")

    # labels depend on the grid: instance properties shadow the class attributes
    @property
    def state_labels(self):  # type: ignore[override]
        return tuple(f"y(x={v:.4g})" for v in grid(self.params.n_grid, self.params.boundary)[0])

    @property
    def state_units(self):  # type: ignore[override]
        return ("mV",) * self.params.n_grid

    @property
    def input_labels(self):  # type: ignore[override]
        return tuple(f"I_inj(x={v:g})" for v in self.params.actuators)

    def _validate(self, p: NerveHHParams) -> None:
        for f in ("kappa_m", "c_m", "g_K", "g_Na", "g_m", "patch", "u_max"):
            v = getattr(p, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"nerve_hh parameter {f} must be positive and finite, got {v!r}")
        grid(p.n_grid, p.boundary)
        for name in ("sensors", "actuators", "disturbance"):
            _check_points(getattr(p, name), name)
        if len(p.noise_map) != len(p.sensors):
            raise ValueError(f"noise_map needs one entry per sensor ({len(p.sensors)}), got {len(p.noise_map)}")

    @property
    def u_high(self) -> np.ndarray:
        return np.full(len(self.params.actuators), self.params.u_max)

    @property
    def domain(self) -> np.ndarray:
        return np.tile([-200.0, 200.0], (self.params.n_grid, 1))

    def stable_step(self) -> float:
        """Largest RK4 step with h * rho(J) <= 2.5 for every y in the env's domain [-200, 200] mV:
        rho(J) <= (4 kappa_m / dx^2 + max |f'|) / c_m (Gershgorin: the Neumann boundary rows have
        2/dx^2 + 2/dx^2; RK4's stability limit on the negative real axis is 2.785)."""
        y = np.linspace(-200.0, 200.0, 8001)
        fp = np.abs(np.gradient(ionic_current(y, self.params), y)).max()
        return 2.5 * self.params.c_m / (4 * self.params.kappa_m / self.dx ** 2 + fp)

    def dynamics(self, x, u, t: float = 0.0) -> np.ndarray:
        p = self.params
        y = np.asarray(x, dtype=float)
        return (p.kappa_m * (self.T @ y) + ionic_current(y, p) + self.B @ np.asarray(u, dtype=float)) / p.c_m

    def sensors(self, x) -> np.ndarray:
        """Noise-free z = h(x) y (linear interpolation at the sensor points)."""
        return self.C @ np.asarray(x, dtype=float)
