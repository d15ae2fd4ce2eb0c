#!/usr/bin/env python
"""Command line of seed 002: the observer-based design of the HH nerve cable and its run.

The design and the runs live in :mod:`tsfuzzy.reproduction.seed002_nerve` (its docstring: usage, outputs,
measured numbers; ``python scripts/seed002_nerve.py --help`` prints it).
"""
from tsfuzzy.reproduction.seed002_nerve import main

if __name__ == "__main__":
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main

    run_main(main, user_errors())
