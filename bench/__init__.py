"""Benchmarks: `python -m bench [NAME ...] [--short]` (make bench runs them all)."""
