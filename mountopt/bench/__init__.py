"""Benchmark: mountopt against the 1985 method and scipy, side by side in one run."""
