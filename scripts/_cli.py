"""Helpers of the command-line scripts, re-exported from the installed packages (the scripts
run as ``python scripts/x.py`` with this folder first on ``sys.path``): argument parsing of
vectors/matrices, loading models and designs, atomic writes, and the one-line error
convention (message on stderr, exit status 2, nothing half-written)."""
from __future__ import annotations

from controllers.cli import load_design, load_model, user_errors
from envs.cli import CLIError, Parser, matrix, vector
from envs.cli import run_main as _run_main
from models.io import atomic_write, write_json

__all__ = ["CLIError", "Parser", "run_main", "vector", "matrix", "load_model", "load_design", "atomic_write",
           "write_json"]


def run_main(main) -> None:
    """Call ``main()`` under :func:`envs.cli.run_main`'s convention (user errors -- ValueError,
    CLIError, LMIError, OSError, MemoryError -- one line, exit 2; Ctrl-C 130; SIGTERM 143)."""
    _run_main(main, user_errors())
