"""Numbers printed in the seed documents (gains, Lyapunov matrices, identified tables, levels) that
the project checks or runs, kept once so tests, the reproductions (tsfuzzy.reproduction) and the
report read the same data.  Data only: no imports beyond numpy.

    thesis_2_models   Tables 2.1, 2.3, 2.4, 2.5 (identified T-S models)
    thesis_2_5        Sec. 2.5 closed-loop gains (Table 2.2, eq. 2.51, TORA)
    thesis_3_5_1      Sec. 3.5.1, Theorem 3.2 on the manipulator: cases 1 and 2
    thesis_3_5_2      Table 3.1, Theorem 3.4 on the cart-pole
    thesis_4          Ch. 4: Tables 4.1, 4.2 (gains, P(theta)), minimum levels, reference model (4.82)
    thesis_5_3_3      Sec. 5.3.3, example (5.23)/(5.24)
    thesis_5_7_1      Sec. 5.7.1, the uncertain descriptor manipulator
    seed001           seed 001: Table I, the full-state gains, the common P
    seed002           seed 002: A1, A2, sigma, rho0, the simulated ratio
    seed003           seed 003: gains (23), (24), K_1..K_9
"""
