"""The laws: the baseline autopilot, the adaptive elements, the Chebyshev basis, the linear model and
its filters, the compiled step, the linear design."""
