"""Seed 001 (Liu, Sun, Sun, Li), Sec. IV: the printed gains and common matrix, as extracted.

The extraction drops every digit "1" and "0" and the minus signs (Table I row 8 prints the partial
gains negative).  Kept here exactly as extracted; the readings (signs, lost digits) are made where
they are used (tests/seeds/test_seed001.py):

* partial-state gains (N = 8): K1 = [2.4222 2.287 0 0], K2 = [24.7666 2.548 0 0];
* full-state gains of Step 1: K1* = [4.593 8.4985 3.9974 2.927], K2* = [6.8366 27.489 6.85 4.2573];
* common matrix P (16 numbers, symmetric as printed; leading zeros lost: ".67" is 0.67 or less);
* Table I: the homotopy's partial-state gains (K1, K2) at its steps 1..8, as extracted (row 8 is
  the final design: -K1_PRINTED, -K2_PRINTED).
"""
import numpy as np

# Table I, rows 1..8: (K1, K2) of the homotopy steps as extracted (lists, as typed)
TABLE_I = [
    ([2.737, 3.6569], [0.93, 6.684]), ([22.33, 42.358], [98.5489, 3.722]), ([-8.223, -98.62], [6.59, 22.6768]),
    ([-26.469, 76.8439], [-5.565, -44.358]), ([-0.675, -63.4798], [55.23, 9.368]),
    ([-23.3796, 4.8496], [-5.4642, -9.974]), ([-2.38, -4.6634], [-2.9667, -0.47]),
    ([-2.4222, -2.287], [-24.7666, -2.548])]
K1_PRINTED = -np.array(TABLE_I[7][0])       # Table I row 8, sign as the text prints the gains
K2_PRINTED = -np.array(TABLE_I[7][1])
K1_FULL_PRINTED = np.array([4.593, 8.4985, 3.9974, 2.927])
K2_FULL_PRINTED = np.array([6.8366, 27.489, 6.85, 4.2573])
P_PRINTED = np.array([[5.2747, 0.67, 0.273, 0.86], [0.67, 0.565, 0.7, 0.84],
                      [0.273, 0.7, 0.54, 0.26], [0.86, 0.84, 0.26, 0.36]])
