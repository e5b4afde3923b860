"""Many plans at once: ``usvplan batch`` and ``plan --seeds N`` on Dask distributed."""
