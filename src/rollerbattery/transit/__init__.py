"""Vehicle transit: compiled nonlinear time integration, results and batches of designs."""
