"""Every registered theorem has a numpy docstring with Parameters, Returns and Examples
(issue 20, item 2), every argument of its signature is documented, and its examples run."""
from __future__ import annotations

import doctest
import inspect
import re

import pytest

from tsfuzzy.controllers.lmi.registry import REGISTRY

#: registered functions not checked here (none left)
NOT_YET: set[str] = set()

THEOREMS = {rec.function.__name__: rec.function for rec in REGISTRY.values()
            if rec.function.__name__ not in NOT_YET}

#: known gaps (name -> reason), run as strict xfail so the test turns red once a docstring is complete
PENDING: dict[str, str] = {}


def _cases():
    return [pytest.param(n, marks=pytest.mark.xfail(reason=PENDING[n], strict=True)) if n in PENDING else n
            for n in sorted(THEOREMS)]

_ENTRY = re.compile(r"^(\*{0,2}[A-Za-z_][A-Za-z0-9_]*(?:\s*,\s*\*{0,2}[A-Za-z_][A-Za-z0-9_]*)*)\s*(?::|$)")


def sections(doc: str) -> dict[str, list[str]]:
    """numpydoc sections of a docstring: a title line underlined by dashes of its length."""
    lines = inspect.cleandoc(doc).splitlines()
    out, name = {}, None
    for k, line in enumerate(lines):
        nxt = lines[k + 1] if k + 1 < len(lines) else ""
        if line.strip() and set(nxt.strip()) == {"-"} and len(nxt.strip()) == len(line.strip()):
            name = line.strip()
            out[name] = []
        elif name is not None and not (set(line.strip()) == {"-"} and k > 0 and lines[k - 1].strip() == name):
            out[name].append(line)
    return out


def documented_parameters(body: list[str]) -> set[str]:
    """The names of a Parameters section: its unindented ``name : type`` (or ``a, b : type``) lines."""
    names = set()
    for line in body:
        if line and not line[0].isspace():
            m = _ENTRY.match(line)
            if m:
                names.update(n.strip().lstrip("*") for n in m.group(1).split(","))
    return names


def test_every_registered_theorem_is_checked():
    """The allow-list names only registered functions, and the rest are all checked."""
    names = {rec.function.__name__ for rec in REGISTRY.values()}
    assert NOT_YET <= names
    assert len(THEOREMS) == len(names - NOT_YET) >= 15


def test_parser_reads_sections_and_entries():
    doc = """Summary.

    Parameters
    ----------
    a, b : float
        Two.
    c : int, optional
        Continued: not an entry.

    Returns
    -------
    int
    """
    s = sections(doc)
    assert list(s) == ["Parameters", "Returns"]
    assert documented_parameters(s["Parameters"]) == {"a", "b", "c"}


@pytest.mark.parametrize("name", _cases())
def test_docstring_has_numpy_sections_and_every_parameter(name):
    fn = THEOREMS[name]
    s = sections(fn.__doc__ or "")
    for sec in ("Parameters", "Returns", "Examples"):
        assert sec in s and any(line.strip() for line in s[sec]), f"{name}: no {sec} section"
    assert "DesignResult" in "\n".join(s["Returns"]), f"{name}: Returns does not name the DesignResult"
    assert any(line.lstrip().startswith(">>>") for line in s["Examples"]), f"{name}: Examples without >>> lines"
    params = [p for p in inspect.signature(fn).parameters if p not in ("self",)]
    missing = [p for p in params if p not in documented_parameters(s["Parameters"])]
    assert not missing, f"{name}: Parameters does not document {missing}"


@pytest.mark.slow
@pytest.mark.parametrize("name", _cases())
def test_docstring_examples_run(name):
    """The Examples run as doctests (ELLIPSIS | NORMALIZE_WHITESPACE) and print what they show."""
    fn = THEOREMS[name]
    tests = doctest.DocTestFinder(recurse=False).find(fn, name, globs={})
    assert tests and tests[0].examples, f"{name}: no doctest examples"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for t in tests:
        runner.run(t)
    res = runner.summarize(verbose=False)
    assert res.attempted > 0 and res.failed == 0, f"{name}: {res.failed} of {res.attempted} examples failed"
