"""Sailing a plan: the fleet supervisor (``usvplan run``), the simulated boat, the voyage log."""
