"""The theorem registry: one record per design method, and what reads it (design.py, the
certificate, METHODS)."""
from __future__ import annotations

import inspect
import subprocess
import sys
from pathlib import Path

import pytest

from tsfuzzy.controllers.certificate import CHECKS
from tsfuzzy.controllers.lmi import METHODS, REGISTRY
from tsfuzzy.controllers.lmi.registry import FLAGS, Flag, Theorem
from tsfuzzy.controllers.lmi.result import LAWS

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def test_every_record_is_complete_and_readable_by_the_certificate():
    assert set(METHODS) == set(REGISTRY) and len(REGISTRY) == 17
    for m, rec in REGISTRY.items():
        assert METHODS[m] is rec.function
        assert rec.bound in CHECKS, (m, rec.bound)          # the certificate can measure what it certifies
        assert rec.law in LAWS, (m, rec.law)
        assert rec.cite and rec.summary and set(rec.needs) <= set(rec.flags) | {"reference"}
        params = inspect.signature(rec.function).parameters
        assert params, m


def test_flags_are_documented_once_and_records_refuse_unknown_ones():
    for f in FLAGS.values():
        assert isinstance(f, Flag) and len(f.help) > 10
    with pytest.raises(ValueError, match="unknown flags"):
        Theorem("x", print, "J0", "regulation", "c", "s", flags=("nosuch",), call=print)


def _design(*args):
    return subprocess.run([sys.executable, str(SCRIPTS / "design.py"), *args], capture_output=True, text=True,
                          timeout=300)


def test_design_cli_help_lists_every_method_and_refuses_stray_flags(tmp_path):
    out = _design("--help")
    assert out.returncode == 0
    for m in REGISTRY:
        assert m in out.stdout
    bad = _design("cartpole_5rule", "robust", "--mu", "3", "--out", str(tmp_path / "d.json"))
    assert bad.returncode == 2 and "--mu does not apply to method robust" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "d.json").exists()
    miss = _design("two_link_9rule", "guaranteed-cost", "--Q", "1", "--out", str(tmp_path / "d.json"))
    assert miss.returncode == 2 and "needs --R, --reference, --x0, --tf" in miss.stderr
