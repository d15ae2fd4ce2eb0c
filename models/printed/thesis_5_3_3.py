"""Printed numbers of thesis Sec. 5.3.3, example (5.23)/(5.24) (Q = 0.1 I, rho^2 = 0.01, phi = 4):
the reference model A_r, D_r, the X blocks of Theorem 5.2 and the gains K1_ik, K2_ik.  Data only;
used by tests/seeds/test_thesis_ch5.py, tsfuzzy.reproduction.thesis_ch5 and tsfuzzy.reproduction.items.ch5."""
import numpy as np

AR = np.array([[0.0, 1.0], [-2.0, -3.0]])
DR = np.array([[0.0], [1.0]])
X_PRINTED = {"X11": [[3.6783, -9.2633], [-9.2633, 109.4131]], "X21": [[0.5044, 0.9124], [-0.5114, -2.8609]],
             "X22": [[362.01, -71.42], [-71.42, 227.28]], "X31": [[-4.92e8, 112.29], [-0.6444, -81775]],
             "X32": [[1.0239, -2.8364], [79.828, -352.48]], "X33": [[4.92e8, -3.107], [-3.1071, 81291]]}


def printed_gains():
    """(K1, K2), each (r = 2, r_e = 2, m = 1, n = 2): K1_ik, K2_ik as printed."""
    K1, K2 = np.zeros((2, 2, 1, 2)), np.zeros((2, 2, 1, 2))
    K1[0, 0], K1[0, 1] = [-8.5519, -1.7772], [-8.7643, -1.8713]
    K1[1, 0], K1[1, 1] = [-6.9749, -2.7477], [-6.8766, -2.7285]
    K2[0, 0], K2[0, 1] = [-0.0271, 1.0333], [-0.0201, 1.0119]
    K2[1, 0], K2[1, 1] = [-0.0111, -0.2714], [0.0302, -0.1605]
    return K1, K2
