#!/usr/bin/env python
"""Command line of the seeds' reproduction report (report.md, report.json).

The design and the runs live in :mod:`tsfuzzy.reproduction.report` (its docstring: usage, outputs,
measured numbers; ``python scripts/reproduce.py --help`` prints it).
"""
import sys

from tsfuzzy.reproduction.report import main

if __name__ == "__main__":
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main

    run_main(lambda: main(sys.argv[1:]), user_errors())
