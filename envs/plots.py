"""Figures of the testbed (matplotlib, Agg backend): the trajectory figure in the layout of
thesis Figs. 3.4-3.6 and the sweep heat maps."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm, Normalize  # noqa: E402

__all__ = ["plot_trajectory", "plot_heatmap"]


def _labels(plant, n: int, m: int):
    sl = list(getattr(plant, "state_labels", ()))[:n]
    su = list(getattr(plant, "state_units", ()))[:n]
    il = list(getattr(plant, "input_labels", ()))[:m]
    iu = list(getattr(plant, "input_units", ()))[:m]
    xs = [f"x{i + 1}" + (f" [{su[i]}]" if i < len(su) else "") for i in range(n)]
    us = [(il[j].split(":")[0] if j < len(il) else f"u{j + 1}") + (f" [{iu[j]}]" if j < len(iu) else "")
          for j in range(m)]
    return xs, us, sl


def plot_trajectory(traj: Mapping[str, Any], env, path: str | Path, *, title: str = "") -> Path:
    """States with references, tracking errors and control inputs (thesis Figs. 3.4, 3.5, 3.6).

    Block 1: x_i(t) dashed, x_ri(t) solid; block 2: e_i = x_i - x_ri; block 3: applied inputs
    u_j(t) (the clipped command dotted where it differs, e.g. under a delay) with the actuator
    limits.  Two panels per row.
    """
    u = env.unwrapped
    n, m = u.n_x, u.n_u
    t = traj["t"]
    x = traj["x"][:, :n]
    xr = traj["x_r"]
    has_ref = u.reference is not None
    e = x - xr
    ua = traj["u"]
    uc = traj["u_cmd"]
    xs, us, long_labels = _labels(u.plant, n, m)
    cols = 2 if max(n, m) > 1 else 1
    rows_x = math.ceil(n / cols)
    rows_u = math.ceil(m / cols)
    nrows = 2 * rows_x + rows_u
    fig = plt.figure(figsize=(5.2 * cols, 1.9 * nrows + 1.0), constrained_layout=True)
    gs = fig.add_gridspec(nrows, cols)

    def panel(row, col):
        return fig.add_subplot(gs[row, col])

    for i in range(n):
        ax = panel(i // cols, i % cols)
        ax.plot(t, x[:, i], "--", color="C0", lw=1.2, label="x")
        if has_ref:
            ax.plot(t, xr[:, i], "-", color="k", lw=0.9, label="x_r")
        ax.set_ylabel(xs[i])
        ax.grid(alpha=0.3)
        if i == 0:
            ax.set_title("states x(t) (dashed)" + (" and references x_r(t) (solid)" if has_ref else ""),
                         fontsize=9, loc="left")
            ax.legend(fontsize=7, loc="best")
    for i in range(n):
        ax = panel(rows_x + i // cols, i % cols)
        ax.plot(t, e[:, i], "-", color="C3", lw=1.0)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(f"e{i + 1}" + xs[i][2:])
        ax.grid(alpha=0.3)
        if i == 0:
            ax.set_title("tracking error e(t) = x(t) - x_r(t)" if has_ref else "state x(t) (regulation error)",
                         fontsize=9, loc="left")
    lo, hi = u.layout.u_low, u.layout.u_high
    for j in range(m):
        ax = panel(2 * rows_x + j // cols, j % cols)
        ax.plot(t[1:], ua[1:, j], "-", color="C2", lw=1.0, label="applied")
        if np.any(uc[1:, j] != ua[1:, j]):
            ax.plot(t[1:], uc[1:, j], ":", color="C1", lw=1.0, label="command")
            ax.legend(fontsize=7, loc="best")
        for b in (lo[j], hi[j]):
            if math.isfinite(b) and abs(b) <= 5 * max(1e-12, np.abs(ua[1:, j]).max(initial=0.0)):
                ax.axhline(b, color="grey", lw=0.6, ls="--")
        ax.set_ylabel(us[j])
        ax.set_xlabel("time (sec)")
        ax.grid(alpha=0.3)
        if j == 0:
            ax.set_title("control input u(t)", fontsize=9, loc="left")
    if traj.get("termination"):
        fig.text(0.01, 0.003, f"terminated: {traj['termination']}", fontsize=8, color="C3")
    if title:
        fig.suptitle(title, fontsize=9)
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _cell_mark(cell: Sequence[Mapping[str, Any]]) -> str:
    """Stability mark and certificate mark of one heat-map cell (all its episodes)."""
    if all(r["diverged"] for r in cell):
        stab = "div"
    elif any(r["diverged"] for r in cell):
        stab = "div?"
    elif all(r["converged"] for r in cell):
        stab = "conv"
    else:
        stab = "~"
    holds = [r["certificate_holds"] for r in cell]
    applies = [bool(r["certificate_applies"]) for r in cell]
    if all(h is None for h in holds):
        cert = ""
    elif all(applies):
        cert = "\u2713" if all(h is True for h in holds) else "\u2717"
    else:
        cert = "(\u2713)" if all(h is True for h in holds) else "(\u2717)"
    return f"{stab} {cert}".strip()


def plot_heatmap(rows: Sequence[Mapping[str, Any]], axes: Sequence[str], metric: str, path: str | Path, *,
                 title: str = "", log: bool | None = None) -> Path:
    """Mean of ``metric`` over episodes (and the other grid axes) on one or two grid axes.

    Cell marks: "conv" converged in every episode, "~" bounded, "div" diverged ("div?" in some);
    \u2713 / \u2717 the certificate applied and held / failed, (\u2713) / (\u2717) it held / failed
    although its hypotheses were not met.
    """
    axes = list(axes)[:2]
    xa = axes[0]
    ya = axes[1] if len(axes) > 1 else None
    xv = sorted({r[xa] for r in rows})
    yv = sorted({r[ya] for r in rows}) if ya else [None]
    Z = np.full((len(yv), len(xv)), np.nan)
    marks = [["" for _ in xv] for _ in yv]
    for iy, y in enumerate(yv):
        for ix, xval in enumerate(xv):
            cell = [r for r in rows if r[xa] == xval and (ya is None or r[ya] == y)]
            if not cell:
                continue
            vals = [r.get(metric) for r in cell]
            # bools count as 0/1: their mean is the fraction
            vals = [float(v) for v in vals if isinstance(v, (int, float)) and math.isfinite(float(v))]
            if vals:
                Z[iy, ix] = float(np.mean(vals))
            marks[iy][ix] = _cell_mark(cell)
    finite = Z[np.isfinite(Z)]
    if log is None:
        log = bool(finite.size) and finite.min() > 0 and finite.max() / finite.min() > 100
    norm = None
    if finite.size:
        vmax = finite.max() if finite.max() > finite.min() else finite.min() + 1
        norm = (LogNorm(vmin=finite.min(), vmax=finite.max()) if log and finite.min() > 0
                else Normalize(vmin=finite.min(), vmax=vmax))
    fig, ax = plt.subplots(figsize=(1.0 + 0.9 * len(xv) + 1.5, 1.2 + 0.6 * len(yv) + 0.8), constrained_layout=True)
    im = ax.imshow(np.ma.masked_invalid(Z), origin="lower", aspect="auto", cmap="viridis", norm=norm)
    ax.set_xticks(range(len(xv)), [f"{v:g}" for v in xv])
    ax.set_xlabel(xa)
    if ya:
        ax.set_yticks(range(len(yv)), [f"{v:g}" for v in yv])
        ax.set_ylabel(ya)
    else:
        ax.set_yticks([])
    for iy in range(len(yv)):
        for ix in range(len(xv)):
            z = Z[iy, ix]
            txt = ("n/a" if not math.isfinite(z) else f"{z:.3g}") + (f"\n{marks[iy][ix]}" if marks[iy][ix] else "")
            ax.text(ix, iy, txt, ha="center", va="center", fontsize=7, color="w" if math.isfinite(z) else "k")
    fig.colorbar(im, ax=ax, label=metric + (" (log)" if log else ""))
    ax.set_title((title + "\n" if title else "") + "conv / ~ bounded / div;  \u2713 held, \u2717 failed; "
                 "(\u2713), (\u2717) hypotheses not met", fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
