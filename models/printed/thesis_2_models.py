"""Thesis Ch. 2, the identified T-S models as printed (one row per rule).

* Table 2.1 (cart-pole, Sec. 2.5.1, the interval T-S model): a21, a22, b21,
  delta a21, delta a22, delta b21 for rules 1..5;
* Table 2.3 (cart-pole, the affine interval model): a20, a21, a22, b21, d a20, d a21, d a22, d b21;
* Table 2.4 (the upper model of Skrjanc et al.): a20, a21, a22, b21 (lower model: -a20, the rest equal);
* Table 2.5 (TORA, Sec. 2.5.3): a23, a41, a43, b41 and their bounds d a23, d a41, d a43, d a44,
  d b41 for rules 1..4.

Data only: numpy, no imports of the project.
"""
import numpy as np

# Table 2.1 (printed): a21, a22, b21, delta a21, delta a22, delta b21 for rules 1..5
TABLE_2_1 = np.array([(16.2703, 0.0, -0.1590, 5.6613, 0.0062, 0.0195), (15.5785, 0.0, -0.1516, 3.3232, 0.0076, 0.0179),
                      (14.9298, 0.0, -0.1313, 1.7417, 0.0204, 0.0158), (13.5178, 0.0, -0.1022, 1.2361, 0.0090, 0.0127),
                      (12.1137, 0.0, -0.0692, 0.811, 0.0040, 0.0087)])
# Table 2.3 (printed): a20, a21, a22, b21, d a20, d a21, d a22, d b21
TABLE_2_3 = np.array([(0, 16.1512, 0, -0.159, 0.9193, 2.2547, 0.00795, 0.01851),
                      (0, 15.6940, 0, -0.1516, 0.8973, 0.5043, 0.00119, 0.01780),
                      (0, 14.8059, 0, -0.1313, 0.7528, 0.6499, 0.00320, 0.01577),
                      (0, 13.5023, 0, -0.1022, 0.5162, 0.7425, 0.00173, 0.01257),
                      (0, 12.1046, 0, -0.0692, 0.4747, 0.5381, 0.01352, 0.00874)])
# Table 2.4 (printed), upper model of Skrjanc et al.: a20, a21, a22, b21 (lower: -a20, the rest equal)
TABLE_2_4_UPPER = np.array([(19.2785, 15.7798, 0, -0.1588), (18.9953, 15.4289, 0, -0.1520),
                            (18.6558, 14.9082, 0, -0.1292), (16.4215, 13.4449, 0, -0.1031),
                            (14.6018, 12.1523, 0, -0.0689)])
# Table 2.5 (printed): a23, a41, a43, b41, d a23, d a41, d a43, d a44, d b41 for rules 1..4
TABLE_2_5 = np.array([(0.0047, -0.1140, 0.0012, 1.0095, 0.0006, 0.0, 0.0055, 0.0, 0.0),
                      (0.0663, 0.0041, 0.0061, 0.9993, 0.0007, 0.0038, 0.0064, 0.0015, 0.0007),
                      (0.1116, 0.1132, -0.0127, 1.0112, 0.0048, 0.0105, 0.0185, 0.0110, 0.0027),
                      (0.0982, 0.1114, -0.0627, 1.0076, 0.0001, 0.0004, 0.0040, 0.0006, 0.0006)])
