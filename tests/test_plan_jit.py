"""The planner's kernels: cached on disk, one note when a run compiles, silent when cached."""

import importlib
import os
import subprocess
import sys

import pytest
from numba.core.registry import CPUDispatcher

from usvplan.plan import jit

# The modules whose kernels are declared with usvplan.plan.jit.kernel.
KERNEL_MODULES = ["ant", "baselines", "heuristic", "lfaco", "moves", "prune"]

# Two small kernels, called in a fresh process; both compile on a cache miss.
SNIPPET = """
import numpy as np
from usvplan.plan.moves import band_clear, segment_clear_f
occ = np.zeros((4, 4), dtype=np.bool_)
assert segment_clear_f(occ, 0.5, 0.5, 3.5, 2.5)
assert band_clear(occ, 0.5, 0.5, 3.5, 2.5, 0.25)
"""


@pytest.mark.parametrize("name", KERNEL_MODULES)
def test_every_kernel_is_declared_with_the_cached_decorator(name):
    module = importlib.import_module(f"usvplan.plan.{name}")
    dispatchers = [v for v in vars(module).values() if isinstance(v, CPUDispatcher)]
    own = [d for d in dispatchers if d.py_func.__module__ == module.__name__]
    assert own, f"{name} has no kernel"
    for d in own:
        assert id(d) in jit._note.kernels, d.py_func.__name__
        assert type(d._cache).__name__ == "FunctionCache", d.py_func.__name__  # cache=True


def _fresh_process(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    done = subprocess.run(
        [sys.executable, "-c", SNIPPET], env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    return done.stderr


def test_a_first_run_says_once_that_it_compiles_and_a_second_loads_the_cache(tmp_path):
    first = _fresh_process(tmp_path)
    assert first.count("compiling the planner's kernels for this machine") == 1, first
    assert "first run only" in first
    assert any(tmp_path.rglob("*.nbi")), "nothing cached"
    second = _fresh_process(tmp_path)
    assert "compiling" not in second, second  # both kernels came from the cache
