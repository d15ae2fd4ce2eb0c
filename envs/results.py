"""The sweep's files (moved from ``envs/sweep.py``): one results.csv row per episode
(:func:`_row`, floats written with ``repr``), the per-design content of summary.json
(:func:`summarize`), and the CSV writer."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["summarize"]


def _row(res: dict, sources, axes) -> dict[str, Any]:
    """One results.csv row: episode, design, grid values, seed, every scalar metric, certificate
    (a failed episode: the ``failed`` reason, no metrics)."""
    row: dict[str, Any] = {"episode": res["index"], "design": sources[res["source"]].label}
    for (name, _), v in zip(axes, res["point"]):
        row[name] = v
    row["seed"] = res["seed"]
    if "failed" in res:
        row["failed"] = res["failed"]
        return row
    met = res["metrics"]
    for k, v in met.items():
        if k == "certificate":
            continue
        if isinstance(v, list):
            for i, x in enumerate(v):
                row[f"{k}[{i}]"] = x
        else:
            row[k] = v
    c = met["certificate"]
    for k in ("kind", "bound", "measured", "holds", "applies"):
        row[f"certificate_{k}"] = c.get(k)
    row["certificate_reasons"] = "; ".join(c.get("reasons") or [])
    row["certificate_verdict"] = c.get("verdict") or _verdict(c)
    row["certificate_covered_by"] = "; ".join(c.get("covered_by") or [])
    return row


def _verdict(c: dict) -> str:
    """A certificate entry's verdict (:func:`controllers.certificate.verdict`) for entries
    without one (a source's own): "no certificate" for kind none."""
    if c.get("kind", "none") == "none":
        return "no certificate"
    if not c.get("applies"):
        return "not covered"
    return {True: "certified", False: "FAILED"}.get(c.get("holds"), "n/a")


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _status(rows: list[dict]) -> str:
    """Grid-point status of one design over its episodes."""
    applies = [r["certificate_applies"] for r in rows]
    holds = [r["certificate_holds"] for r in rows]
    if any(a and h is False for a, h in zip(applies, holds)):
        return "certificate failed"
    if all(r["diverged"] for r in rows):
        return "diverged"
    if all(a for a in applies) and all(h for h in holds):
        return "certificate held"
    if all(r["converged"] for r in rows):
        return "stable, certificate not applicable"
    if any(r["diverged"] for r in rows):
        return "diverged in some episodes"
    return "bounded, not converged"


def summarize(rows: list[dict], sources, axes, metric: str) -> dict[str, Any]:
    """summary.json's per-design content.  Failed episodes (a worker died twice, or timed out)
    count in ``episodes_failed`` / ``episodes_failed_at`` and nowhere else."""
    out = {}
    for si, src in enumerate(sources):
        every = [r for r in rows if r["design"] == src.label]
        lost = [r for r in every if r.get("failed")]
        mine = [r for r in every if not r.get("failed")]
        pts: dict[tuple, list] = {}
        for r in mine:
            pts.setdefault(tuple(r[a] for a, _ in axes), []).append(r)
        points = []
        lists = {"certificate held": [], "certificate failed": [], "stable, certificate not applicable": [],
                 "diverged": [], "diverged in some episodes": [], "bounded, not converged": []}
        for key, rs in pts.items():
            grid = {a: v for (a, _), v in zip(axes, key)}
            st = _status(rs)
            vals = [r.get(metric) for r in rs if isinstance(r.get(metric), (int, float))]
            reasons = sorted({x for r in rs
                              for x in (r["certificate_reasons"].split("; ") if r["certificate_reasons"] else [])})
            verdicts = sorted({r.get("certificate_verdict", "") for r in rs})
            points.append({"grid": grid, "episodes": len(rs), "status": st,
                           "verdict": verdicts[0] if len(verdicts) == 1 else "mixed: " + ", ".join(verdicts),
                           "covered_by": sorted({r["certificate_covered_by"] for r in rs
                                                 if r.get("certificate_covered_by")}),
                           "applies": sum(bool(r["certificate_applies"]) for r in rs),
                           "holds": sum(r["certificate_holds"] is True for r in rs),
                           "converged": sum(bool(r["converged"]) for r in rs),
                           "diverged": sum(bool(r["diverged"]) for r in rs),
                           metric: float(np.mean(vals)) if vals else None,
                           "reasons_not_applicable": reasons})
            lists[st].append(grid)
        own = [r for r in mine if not r.get("certificate_covered_by")]   # the design's own kind, not "stable"
        kind = (own or mine)[0]["certificate_kind"] if mine else None
        n_app = sum(bool(r["certificate_applies"]) for r in mine)
        app = [bool(r["certificate_applies"]) for r in mine]
        held = [r["certificate_holds"] for r in mine]
        out[src.label] = {
            "source": getattr(src, "path", None) or src.kind, "certificate_kind": kind, "episodes": len(mine),
            "episodes_failed": len(lost),
            "episodes_failed_at": [{**{a: r[a] for a, _ in axes}, "seed": r["seed"], "reason": r["failed"]}
                                   for r in lost],
            "counts": {
                "certified": sum(r.get("certificate_verdict") == "certified" for r in mine),
                "certified_by_margins": sum(r.get("certificate_verdict") == "certified"
                                            and bool(r.get("certificate_covered_by")) for r in mine),
                "certificate_failed": sum(r.get("certificate_verdict") == "FAILED" for r in mine),
                "not_covered": sum(r.get("certificate_verdict") == "not covered" for r in mine),
                "certificate_applied": n_app,
                "applied_and_held": sum(a and h is True for a, h in zip(app, held)),
                "applied_and_failed": sum(a and h is False for a, h in zip(app, held)),
                "not_applicable_but_held": sum((not a) and h is True for a, h in zip(app, held)),
                "not_applicable_but_stable": sum((not a) and bool(r["converged"]) for a, r in zip(app, mine)),
                "converged": sum(bool(r["converged"]) for r in mine),
                "diverged": sum(bool(r["diverged"]) for r in mine),
            },
            "certified_at": [p["grid"] for p in points if p["verdict"] == "certified"],
            "not_covered_at": [p["grid"] for p in points if p["verdict"] == "not covered"],
            "held_at": lists["certificate held"], "failed_at": lists["certificate failed"],
            "stable_without_certificate_at": lists["stable, certificate not applicable"],
            "diverged_at": lists["diverged"] + lists["diverged in some episodes"],
            "bounded_not_converged_at": lists["bounded, not converged"],
            "points": points,
        }
    return out


def _write_csv(path: Path, rows: list[dict]) -> None:
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols and k != "failed":
                cols.append(k)
    if any("failed" in r for r in rows):
        cols.append("failed")
    with open(path, "w", newline="") as fh:
        wr = csv.writer(fh, lineterminator="\n")
        wr.writerow(cols)
        for r in rows:
            wr.writerow([_fmt(r.get(c)) for c in cols])
