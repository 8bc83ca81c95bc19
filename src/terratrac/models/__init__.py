"""Layer 1: the paper's equations as pure, vectorized NumPy functions."""
