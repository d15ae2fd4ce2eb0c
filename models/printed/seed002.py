"""Seed 002 (fuzzy observer-based H-infinity tracking of the HH nerve cable), printed numbers (Sec. V).

``PRINTED``: the local slopes A1, A2 of the two-rule fuzzy model, the approximation bound sigma of
Theorem 1, the attenuation level rho0 of (37) and the simulated ratio
int ||R ybar||^2 / int ||v||^2 that the text compares with rho0^2.  Data only, no imports.
"""

PRINTED = {"A1": -0.8089, "A2": -2.6473, "sigma": 1.67e-2, "rho0": 0.0440, "ratio": 0.01712}
