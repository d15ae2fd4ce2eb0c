"""Thesis Sec. 3.5.2, Table 3.1 (Theorem 3.4 on the 5-rule cart-pole), printed numbers.

``TABLE31_K[(q, r)]``: the rows K11, K12, K21, K22 (columns: rules i = 1..5) of the tracking gains
K1_i = [K11 K12] on x and K2_i = [K21 K22] on x_r for the weights Q = q I, R = r; ``TABLE31_J0[(q, r)]``
the printed bound J0 (p. 65).  Kept as typed (lists); ``np.array(TABLE31_K[q, r])`` is the 4 x 5 table.
Data only, no imports.
"""

# Table 3.1: rows K11, K12, K21, K22 for rules i = 1..5, two weight sets (Q = q I, R = r)
TABLE31_K = {
    (1e5, 1.0): [[15213, 15862, 14646, 12155, 5978.4], [1789.5, 1866.4, 1723.4, 1429.5, 695.85],
                 [-14252, -14864, -13725, -11385, -5545.2], [-1777.9, -1854.4, -1712.3, -1420.3, -691.53]],
    (5e4, 2.0): [[5382.8, 5611.4, 5180.7, 4300.6, 2187.1], [1070.6, 1117.2, 1031.5, 855.04, 422.08],
                 [-4014.4, -4189, -3867.6, -3205.7, -1586], [-846.74, -883.58, -815.79, -676.21, -334.03]],
}
TABLE31_J0 = {(1e5, 1.0): 1.26e9, (5e4, 2.0): 6.65e8}
