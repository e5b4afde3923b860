"""Benchmarks behind ``usvplan bench``: our planners against baselines and the paper."""
