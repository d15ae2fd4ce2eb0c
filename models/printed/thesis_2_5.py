"""Thesis Sec. 2.5 (illustrative examples of Ch. 2), printed controller gains.

* Table 2.2 (Sec. 2.5.1, cart-pole): K_i = [K_i1, K_i2], i = 1..5, of the H-infinity tracking PDC
  u = sum_j mu_j K_j (x - x_r) of [66] (the law of eq. 2.45 on the tracking error), designed on
  the Table 2.1 interval model; the rules of ``models.library.cartpole_5rule``.
* Eq. (2.51) (Sec. 2.5.2, buck converter): K1, K2 of the set-point law
  u = -mu_1 K1 (x - x_d) - mu_2 K2 (x - x_d) + (x2d + V_D) / (V_in + V_D + R_M x1).
* Sec. 2.5.3 (TORA): K1..K4 of u = sum_i mu_i K_i x on the transformed state (2.54).
* Eq. (2.50) (Sec. 2.5.2): the identified buck model, A_1 = A_2 = BUCK_A, B_i = [BUCK_B[i], 0],
  delta B_i = [BUCK_DB[i], 0] (V_in in [27, 33] V).
"""
import numpy as np

# Table 2.2: rows i = 1..5, columns K_i1, K_i2 -> shape (5, 1, 2) (one input)
TABLE_2_2_K = np.array([[780.0632, 244.1326], [800.652, 250.8751], [799.3351, 247.0909],
                        [861.6303, 266.3371], [986.8387, 304.1544]])[:, None, :]
# eq. (2.50): A (both rules), B_1, B_2 and delta B_1, delta B_2 (first entries; the second are 0)
BUCK_A = 1e3 * np.array([[0.0, -10.14], [4.938, -0.823]])
BUCK_B = (301.68e3, 312.64e3)
BUCK_DB = (211.5, 209.9)
# eq. (2.51)
BUCK_K = np.array([[0.0541, -0.0298], [0.0878, -0.0339]])[:, None, :]
# Sec. 2.5.3, p. 39
TORA_K = np.array([[17.1021, -8.3725, -6.1768, -10.4373], [15.8944, -7.6050, -5.7597, -9.7674],
                   [14.5570, -6.8362, -5.2915, -9.0124], [15.1720, -7.2377, -5.5140, -9.3890]])[:, None, :]
