#!/usr/bin/env python
"""Command line of seed 001: the homotopy design of the flexible-joint robot and its runs.

The design and the runs live in :mod:`tsfuzzy.reproduction.seed001_homotopy` (its docstring: usage, outputs,
measured numbers; ``python scripts/seed001_homotopy.py --help`` prints it).
"""
from tsfuzzy.reproduction.seed001_homotopy import main

if __name__ == "__main__":
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main

    run_main(main, user_errors())
