#!/usr/bin/env python
"""Command line of thesis Ch. 5 (descriptor systems): example (5.23), Sec. 5.7.1 on the two-link
manipulator, Figs. 5.3-5.8.

The design and the runs live in :mod:`tsfuzzy.reproduction.thesis_ch5` (its docstring: usage, outputs,
measured numbers; ``python scripts/thesis_ch5.py --help`` prints it).
"""
from tsfuzzy.reproduction.thesis_ch5 import main

if __name__ == "__main__":
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main

    run_main(main, user_errors())
