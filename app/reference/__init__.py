"""Ground truth: the Monte Carlo estimator, brute-force quadrature, Mitsuba export, the shadow ratio estimator."""
