"""What is flown and how: scenarios, the runner, sweeps, claims, regression, benchmarks."""
