"""Benchmarks and result writers; run each as ``python -m experiments.NAME`` from the repository."""
