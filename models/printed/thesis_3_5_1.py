"""Thesis Sec. 3.5.1 (Theorem 3.2 on the 9-rule two-link manipulator), printed numbers, case 2:
Q = 10e3 I, R = diag(2, 2) (p. 61).  The thesis prints alpha and J0 and "some of the obtained
controller parameters": the gains of rules 1, 5 and 9 only (K1_j on x, K2_j on x_r), not a or P.
(Case 1's a, alpha, J0, P and all nine gains are in tests/seeds/_lmi_seed_data.py.)"""
import numpy as np

CASE2_Q, CASE2_R = 10e3, 2.0                     # Q = 10e3 I, R = diag(2, 2)
CASE2_ALPHA, CASE2_J0 = 2.1e4, 1.2716e8
CASE2_RULES = (0, 4, 8)                          # rules 1, 5, 9 (0-based)
CASE2_K1 = np.array([[[-656, -242.2, -368.3, 45.82], [-950.7, -89.21, -1183, -325.5]],        # K11
                     [[-690.5, -224.2, -462.8, 2.455], [-844.5, -98.45, -1005, -261.1]],      # K15
                     [[-751.2, -225, -550.2, -25.48], [-908.9, -111, -1067, -272.7]]], float)  # K19
CASE2_K2 = np.array([[[578.9, 197.7, 369.4, -34.94], [920.9, 82.7, 1141, 297.3]],             # K21
                     [[618.6, 184.2, 459.4, 3.857], [813.5, 88.44, 971, 239.2]],              # K25
                     [[678.7, 185.7, 543.1, 29.18], [872.4, 99.12, 1031, 250]]], float)       # K29
