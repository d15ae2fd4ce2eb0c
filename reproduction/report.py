"""Regenerate the seeds' reproduced tables, numbers and figures into one report.

    python scripts/reproduce.py [--only ID|SECTION ...] [--quick] [--workers N] [--out runs/reproduce]

Writes OUT/report.md (counts per verdict -- reproduced, explained, differs, not applicable, error --,
one table: item, published, ours, tolerance, verdict, run time; then the
explanations and the figures, which lie beside it in OUT) and OUT/report.json (the same rows as
data).  Items are the functions of the package tsfuzzy.reproduction.items (one per number or figure,
one module per chapter or seed); ``--only`` selects items by id or by a substring of their section
(e.g. ``--only 003`` or ``--only "Sec. 4.5"``); ``--quick`` runs only the items marked quick (a few seconds each).  An
item that raises is reported with verdict "error" and the message; the others still run (exit
status 1 then).  OUT follows the other scripts' output rules (models.io.StagingDir): it holds exactly
this report afterwards -- an earlier report there, with its figure folders, is replaced as a whole,
a folder with other files is refused -- and nothing is written on an error or an interrupt (Ctrl-C:
exit 130, SIGTERM: 143); a bad --only is exit status 2.  ``--workers N`` (default: the CPUs
available) runs the items in N processes, long items first, each shared design computed once;
the report is the serial run's (``--workers 1``) but for the run times.
"""
from __future__ import annotations

import argparse
import sys
import time
import traceback
from pathlib import Path
from types import SimpleNamespace

from tsfuzzy.models.io import naming
from tsfuzzy.models.ts_model import dumps_json

from . import items as R

#: The verdicts in the order the report counts them (reproduction/items/core.py defines them).
VERDICTS = ("reproduced", "explained", "differs", "not applicable", "error")


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, (int, float)) for x in v):
        return "[" + ", ".join(f"{x:.5g}" for x in v) + "]"      # a table column
    return str(v)


def _tol(compare) -> str:
    kind, tol = compare
    if kind in ("equal", "na"):
        return {"equal": "equal", "na": "-"}[kind]
    return {"rel": f"rel {tol:g}", "abs": f"abs {tol:g}", "below": f"< {tol:g}", "above": f"> {tol:g}"}[kind]


def _cell(v) -> str:
    return _fmt(v).replace("|", "\\|")


def select(only, quick: bool) -> list:
    items = list(R.ITEMS)
    if only:
        keys = list(only)
        items = [it for it in items if any(k == it.id or k in it.section or k in it.id for k in keys)]
        if not items:
            from tsfuzzy.envs.cli import CLIError

            raise CLIError(f"--only {' '.join(keys)} matches no item; ids: " + ", ".join(it.id for it in R.ITEMS))
    if quick:
        items = [it for it in items if it.quick]
    return items


def _run_one(it, ctx) -> dict:
    """One item as a report row (an item that raises is a row with verdict "error")."""
    t0 = time.perf_counter()
    try:
        res = it.fn(ctx)
        v = R.verdict(res)
        row = {"id": it.id, "section": it.section, "title": it.title, "published": res.published,
               "ours": res.ours, "tolerance": _tol(res.compare), "verdict": v,
               "explanation": res.explanation + (f" (shown by {res.shown_by})" if res.shown_by else ""),
               "shown_by": res.shown_by,
               "figures": res.figures, "details": res.details}
    except Exception as exc:  # noqa: BLE001 - one failing item must not hide the others
        row = {"id": it.id, "section": it.section, "title": it.title, "published": None, "ours": None,
               "tolerance": "", "verdict": "error", "explanation": f"{type(exc).__name__}: {exc}", "shown_by": "",
               "figures": [], "details": {"traceback": traceback.format_exc(limit=3)}}
    row["run_s"] = time.perf_counter() - t0
    return row


def _log_row(log, row) -> None:
    log(f"    {row['verdict']}: published {_fmt(row['published'])}, ours {_fmt(row['ours'])} "
        f"({row['run_s']:.1f} s)")


_WORKER_CTX = None


def _worker_init(out: str, cache_dir: str) -> None:
    global _WORKER_CTX
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)     # the parent handles Ctrl-C and stops the workers
    _WORKER_CTX = SimpleNamespace(out=Path(out), cache=R.SharedCache(cache_dir))


def _worker_item(item_id: str) -> dict:
    import pickle

    it = next(i for i in R.ITEMS if i.id == item_id)
    row = _run_one(it, _WORKER_CTX)
    try:
        pickle.dumps(row)
    except Exception:  # noqa: BLE001 - a row the parent cannot receive is shown as text
        row = {**row, "ours": _fmt(row["ours"]), "published": _fmt(row["published"]),
               "details": {k: repr(v) for k, v in row["details"].items()}}
    return row


def default_workers() -> int:
    """The CPUs this process may use (``--workers`` default)."""
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def run(items, out: Path, log=print, workers: int = 1) -> list[dict]:
    """Run ``items``; their figures go into ``out`` (an existing folder: main's staging folder).

    ``workers > 1``: the items run in that many processes (spawned), the long ones (not ``quick``)
    handed out first; designs shared by several items are computed once (``items.SharedCache``);
    the rows come back in the order of ``items``, with the same numbers and verdicts as the serial
    run (only ``run_s`` differs).  A worker that dies (killed, out of memory) stops the report with
    a CLIError naming the items it was running; an interrupt stops every worker."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    items = list(items)
    if workers == 1 or len(items) <= 1:
        ctx = SimpleNamespace(out=out, cache={})
        rows = []
        for it in items:
            log(f"[{it.id}] {it.title} ...")
            rows.append(_run_one(it, ctx))
            _log_row(log, rows[-1])
        return rows
    import multiprocessing as mp
    import tempfile
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    order = sorted(range(len(items)), key=lambda k: (items[k].quick, k))     # long items first
    rows: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="reproduce-cache-") as cache_dir:
        ex = ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=mp.get_context("spawn"),
                                 initializer=_worker_init, initargs=(str(out), cache_dir))
        try:
            pending = {ex.submit(_worker_item, items[k].id): items[k] for k in order}
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for f in done:
                    it = pending.pop(f)
                    try:
                        row = f.result()
                    except BrokenProcessPool:
                        from tsfuzzy.envs.cli import CLIError

                        raise CLIError("a worker process died (killed or out of memory) while the report ran; "
                                       f"unfinished items: {', '.join(i.id for i in [it, *pending.values()])}; "
                                       "nothing written (rerun with fewer --workers)") from None
                    rows[it.id] = row
                    log(f"[{it.id}] {it.title} ...")
                    _log_row(log, row)
        finally:
            ex.shutdown(wait=False, cancel_futures=True)
            for p in mp.active_children():          # an interrupt or an error: no worker outlives the report
                p.terminate()
            for p in mp.active_children():
                p.join(5)
    return [rows[it.id] for it in items]


def write_report(rows, out: Path, quick: bool) -> Path:
    L = ["# Reproduction report", "",
         f"{len(rows)} items{' (--quick)' if quick else ''}; "
         + ", ".join(f"{sum(r['verdict'] == v for r in rows)} {v}"
                     for v in VERDICTS), "",
         "| id | item | published | ours | tolerance | verdict | run time (s) |",
         "|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['id']} | {_cell(r['section'] + ': ' + r['title'])} | {_cell(r['published'])} | "
                 f"{_cell(r['ours'])} | {r['tolerance']} | {r['verdict']} | {r['run_s']:.1f} |")
    L += ["", "## Explanations", ""]
    for r in rows:
        if r["explanation"]:
            L.append(f"* **{r['id']}** ({r['verdict']}): {r['explanation']}")
    figs = [(r["id"], f) for r in rows for f in r["figures"]]
    if figs:
        L += ["", "## Figures", ""]
        for i, f in figs:
            L.append(f"* {i}: ![{i}]({f})")
    path = out / "report.md"
    with naming(path), open(path, "w") as fh:
        fh.write("\n".join(L) + "\n")

    def jsonable(v):
        if isinstance(v, dict):
            return {k: jsonable(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [jsonable(x) for x in v]
        if hasattr(v, "item"):
            return v.item()
        return v

    with naming(out / "report.json"), open(out / "report.json", "w") as fh:
        fh.write(dumps_json(jsonable(rows), indent=1))
    return path


#: what a report folder holds (StagingDir replaces a folder of these; item figure folders are
#: rollout folders, models.io.RUN_OUTPUTS)
REPORT_OUTPUTS = ("report.md", "report.json")


def main(argv=None) -> int:
    from tsfuzzy.envs.cli import OUT_DIR_HELP, Parser
    from tsfuzzy.models.io import StagingDir

    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", nargs="+", metavar="ID|SECTION", help="items by id or section substring")
    p.add_argument("--quick", action="store_true", help="only the quick items")
    p.add_argument("--out", default="runs/reproduce", help="report folder (default runs/reproduce); " + OUT_DIR_HELP)
    p.add_argument("--list", action="store_true", help="list the items and exit")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes running the items (default: the CPUs available, %d here); 1: serial, in "
                        "this process" % default_workers())
    args = p.parse_args(argv)
    if args.list:
        for it in R.ITEMS:
            print(f"{it.id:24s} {'quick' if it.quick else '     '}  {it.section}: {it.title}")
        return 0
    items = select(args.only, args.quick)
    workers = default_workers() if args.workers is None else args.workers
    if workers < 1:
        from tsfuzzy.envs.cli import CLIError

        raise CLIError(f"--workers must be >= 1, got {workers}")
    out = Path(args.out)
    with StagingDir(out, outputs=REPORT_OUTPUTS, folders=("*",)) as stage:   # refuses a foreign --out now
        rows = run(items, stage.tmp, log=lambda s: print(s, file=sys.stderr), workers=workers)
        write_report(rows, stage.tmp, args.quick)
    print(f"wrote {out / 'report.md'} ({len(rows)} items)")
    return 1 if any(r["verdict"] == "error" for r in rows) else 0
