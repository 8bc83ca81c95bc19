"""Layer 3: the recursive least squares filter and the online traction estimator."""
