"""tsfuzzy.reproduction: the seeds' reproductions (the layer of the scripts: it imports
``models``, ``controllers`` and ``envs``; none of them imports it).

    thesis_ch2_buck               thesis Sec. 2.5.2 / Fig. 2.8: the buck converter's law (2.51), printed and our
                                  Thm 2.1 gains on TSFuzzy/Buck-v0 (item ch2-fig2.8)
    thesis_ch4, thesis_ch4_figs   thesis Ch. 4 (parametric Lyapunov functions): tables, Fig. 4.1 map,
                                  Figs. 4.2-4.9 runs (scripts/thesis_ch4.py)
    thesis_ch5                    thesis Ch. 5 (descriptor systems) (scripts/thesis_ch5.py)
    seed001_homotopy              seed 001's homotopy design and runs (scripts/seed001_homotopy.py)
    seed002_nerve                 seed 002's nerve-cable design and runs (scripts/seed002_nerve.py)
    items                         the report's registry: one function per reproduced number or figure
    report                        runs the items into report.md / report.json (scripts/reproduce.py)

The numbers the seeds print live once in :mod:`tsfuzzy.models.printed`; the modules here and the
tests read them from there.  Each ``main(argv)`` is the command line of the script named beside it
(scripts/ holds thin front-ends that call it).
"""
