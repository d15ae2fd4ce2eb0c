"""The theorem reference page, generated from the records of ``controllers.lmi.registry``."""
from __future__ import annotations

from pathlib import Path


def write_theorem_reference(path: Path) -> None:
    """Write the Markdown page: one table of every design method, then one section per theorem
    with its record and the function's own docstring (autodoc)."""
    from tsfuzzy.controllers.lmi import REGISTRY
    from tsfuzzy.controllers.lmi.registry import FLAGS

    lines = ["# Theorem reference", "",
             "Generated from the theorem records (`tsfuzzy.controllers.lmi.registry`): every design method of "
             "`scripts/design.py`, the library function, the certificate kind its results carry (checked on a "
             "run by `tsfuzzy.controllers.certificate`), the control law, the seed it implements and the flags "
             "it takes.", "",
             "| method | function | certificate | law | seed |", "|---|---|---|---|---|"]
    for m, rec in REGISTRY.items():
        fn = f"{rec.function.__module__}.{rec.function.__name__}"
        lines.append(f"| [`{m}`](#{m}) | `{rec.function.__name__}` | `{rec.bound}` | `{rec.law}` | {rec.cite} |")
    for m, rec in REGISTRY.items():
        fn = f"{rec.function.__module__}.{rec.function.__name__}"
        flags = ", ".join(f"`{FLAGS[f].option}`" for f in rec.flags)
        needs = ", ".join("`--" + f.replace("_", "-") + "`" for f in rec.needs) or "nothing"
        lines += ["", f"({m})=", f"## {m}", "", rec.summary + ".", "",
                  f"* function: `{fn}`", f"* certificate kind: `{rec.bound}`; control law: `{rec.law}`",
                  f"* seed: {rec.cite}", f"* flags: {flags}", f"* needs: {needs}", "",
                  "```{eval-rst}", f".. autofunction:: {fn}", "   :no-index:", "```"]
    path.parent.mkdir(parents=True, exist_ok=True)
    text = "\n".join(lines) + "\n"
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
