"""Seed 001 (Liu, Sun, Sun, Li), Sec. IV: the printed gains and common matrix, as extracted.

The extraction drops every digit "1" and "0" and the minus signs (Table I row 8 prints the partial
gains negative).  Kept here exactly as extracted; the readings (signs, lost digits) are made where
they are used (tests/seeds/test_seed001.py):

* partial-state gains (N = 8): K1 = [2.4222 2.287 0 0], K2 = [24.7666 2.548 0 0];
* full-state gains of Step 1: K1* = [4.593 8.4985 3.9974 2.927], K2* = [6.8366 27.489 6.85 4.2573];
* common matrix P (16 numbers, symmetric as printed; leading zeros lost: ".67" is 0.67 or less).
"""
import numpy as np

K1_PRINTED = np.array([2.4222, 2.287])
K2_PRINTED = np.array([24.7666, 2.548])
K1_FULL_PRINTED = np.array([4.593, 8.4985, 3.9974, 2.927])
K2_FULL_PRINTED = np.array([6.8366, 27.489, 6.85, 4.2573])
P_PRINTED = np.array([[5.2747, 0.67, 0.273, 0.86], [0.67, 0.565, 0.7, 0.84],
                      [0.273, 0.7, 0.54, 0.26], [0.86, 0.84, 0.26, 0.36]])
