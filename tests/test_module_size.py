"""No module of the package or the scripts over 500 lines (issue 20, "Done when"): a module that
grows past it is split by concern (a subpackage whose ``__init__`` re-exports, or a sibling module)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIMIT = 500
FOLDERS = ("models", "controllers", "envs", "scripts", "tsfuzzy", "reproduction")

#: Modules still over the limit that other branches of issue 20 are splitting.  Each entry must
#: still be over the limit (the second test fails for a stale entry): the lead removes them as
#: those branches are merged, until the list is empty.
ALLOWED = {
}


def _sizes() -> dict[str, int]:
    out = {}
    for folder in FOLDERS:
        base = ROOT / folder
        if not base.is_dir():
            continue
        for p in base.rglob("*.py"):
            if "__pycache__" in p.parts:
                continue
            out[p.relative_to(ROOT).as_posix()] = len(p.read_text(encoding="utf-8").splitlines())
    return out


def test_no_module_over_the_limit():
    sizes = _sizes()
    assert "controllers/lmi/core.py" in sizes and len(sizes) > 100      # the walk found the package
    over = {f: n for f, n in sorted(sizes.items()) if n > LIMIT and f not in ALLOWED}
    assert not over, f"modules over {LIMIT} lines (split them by concern): {over}"


def test_the_allow_list_names_only_modules_still_over_the_limit():
    sizes = _sizes()
    stale = sorted(f for f in ALLOWED if sizes.get(f, 0) <= LIMIT)
    assert not stale, f"remove from ALLOWED in {Path(__file__).name} (missing or now within {LIMIT} lines): {stale}"
