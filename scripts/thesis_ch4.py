#!/usr/bin/env python
"""Command line of thesis Ch. 4 (parametric Lyapunov functions): Example (4.30), Table 4.1, the
pendulum (4.81), Table 4.2, Fig. 4.1 and Figs. 4.2-4.9.

The design and the runs live in :mod:`tsfuzzy.reproduction.thesis_ch4` (its docstring: usage, outputs,
measured numbers; ``python scripts/thesis_ch4.py --help`` prints it).
"""
from tsfuzzy.reproduction.thesis_ch4 import main

if __name__ == "__main__":
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main

    run_main(main, user_errors())
