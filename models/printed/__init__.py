"""Numbers printed in the seed documents (gains, Lyapunov matrices) that the project checks or runs,
kept once so tests, reproduction scripts and the report read the same data.  Data only: no
imports beyond numpy."""
