"""The printed Sec. 5.7.1 numbers, for the seed tests: they live in models.printed.thesis_5_7_1."""
from tsfuzzy.models.printed.thesis_5_7_1 import FLF_K1, FLF_K2, PLF_K1, PLF_K2, X_PRINTED, per_rule

__all__ = ["FLF_K1", "FLF_K2", "PLF_K1", "PLF_K2", "X_PRINTED", "per_rule"]
