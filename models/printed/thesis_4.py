"""Thesis Ch. 4 (robust H-infinity control with parametric Lyapunov functions), printed numbers.

* Table 4.1 (example (4.30), Sec. 4.5.1, gamma^2 = 0.1): the gains K_i = [K1i K2i K3i K4i],
  i = 1..4, of the parametric-LF design (Algorithm 4.2) and of the fixed-LF design (Thm 4.4), and
  the printed P(theta) = P0 + theta_1 P1 + theta_2 P2 of the PLF design (text, p. 88).
* The minimum levels printed in Secs. 4.5.1 / 4.5.2: min gamma^2 of example (4.30) with the fixed
  LF (Thm 4.4) and the PLF (Algorithm 4.2), min rho^2 of the pendulum with the fixed LF (Thm 4.6)
  and the PLF; the levels at which Tables 4.1 and 4.2 are designed.
* The reference model (4.82) of the pendulum's tracking examples: x_r' = A_r x_r + D_r r.
* Table 4.2 (pendulum (4.81), Sec. 4.5.2, rho^2 = 0.05): the tracking gains [K1i | K2i] (on e and
  x_r), i = 1, 2, of the PLF and the fixed-LF design, and the printed P0..P3 (text, p. 94).

The gains are kept as the rows the thesis prints (lists, as typed); ``np.array(K, float)[:, None, :]``
is the (r, m = 1, n) gain array of the PDC law.  Data only: numpy, no imports of the project.
"""
import numpy as np

# Secs. 4.5.1 / 4.5.2: the printed minimum levels and the levels of Tables 4.1 / 4.2
MIN_LEVELS = {"fixed_gamma2": 0.087, "plf_gamma2": 0.076, "fixed_rho2": 0.0326, "plf_rho2": 0.01}
TABLE41_GAMMA2, TABLE42_RHO2 = 0.1, 0.05
# reference model (4.82)
AR_482 = np.array([[0.0, 1.0], [-4.0, -3.0]])
DR_482 = np.array([[0.0], [1.0]])
# Table 4.1, gamma^2 = 0.1: rows K_i = [K1i K2i K3i K4i]
K41_PLF = [[-41.87, -379.3, 135.8, 26.85], [-42.09, -381.6, 136.7, 27.02],
           [-34.73, -310.3, 110.0, 21.76], [-35.12, -314.1, 111.4, 22.06]]
K41_FLF = [[-124.7, -1472, 604.2, 99.60], [-124.5, -1469, 603.3, 99.44],
           [-105.4, -1238, 506.7, 83.60], [-107.6, -1265, 517.7, 85.42]]
# Table 4.2, rho^2 = 0.05: rows [K11i K21i | K12i K22i] (K1i on e, K2i on x_r)
K42_PLF = [[10.139, 2.4517, 0.1307, 0.0123], [9.3189, 3.0388, 0.2819, 0.0627]]
K42_FLF = [[58.624, 27.700, 0.2215, 0.2055], [63.365, 29.703, 0.4579, 0.2542]]


def sym(rows):
    """Symmetric matrix from its printed lower triangle."""
    n = len(rows)
    M = np.zeros((n, n))
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            M[i, j] = M[j, i] = v
    return M


# Table 4.1 text, p. 88: P(theta) of the PLF design at gamma^2 = 0.1
P41 = (sym([[0.1814], [1.6846, 23.09], [-0.6131, -9.4643, 4.2464], [-0.1211, -1.873, 0.8597, 0.263]]),
       1e-6 * sym([[-0.743], [-7.247, 25.319], [3.6347, 20.19, 93.15], [0.5971, -0.992, 10.07, 5004]]),
       sym([[0.0202], [0.2603, 3.0825], [-0.0986, -1.3846, 0.6414], [-0.0196, -0.2604, 0.12, 0.0191]]))
# Table 4.2 text, p. 94: P(theta) of the PLF tracking design at rho^2 = 0.05
P42 = (sym([[791.26], [2.5845, 0.9442], [-0.4872, 0.0088, 0.3973], [1.7213, 0.00528, 0.0843, 0.1047]]),
       sym([[-19.747], [-0.00658, 0], [-1.6611, -0.00658, 0.01407], [0.03455, 0, -0.00262, 0.00297]]),
       sym([[4.9563], [0, -0.00216], [-0.3686, 0, -0.0002], [-0.4591, -0.00216, -0.00024, -0.00103]]),
       sym([[-119.09], [0, 0], [-0.8038, 0, 0.0155], [-0.3571, 0, -0.0014, 0.001275]]))
