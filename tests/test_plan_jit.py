"""The planner's kernels: cached on disk, one note when a run compiles, silent when cached."""

import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest
from numba.core.registry import CPUDispatcher

from usvplan.plan import jit

PACKAGE = Path(__file__).resolve().parents[1] / "usvplan"


def _kernel_modules() -> list[str]:
    """Every module that declares a kernel (a line starting ``@kernel``), found in the source
    so that a module moved or added is checked without editing this list."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if any(line.startswith("@kernel") for line in path.read_text().splitlines()):
            rel = path.relative_to(PACKAGE.parent).with_suffix("")
            found.append(".".join(rel.parts))
    return found


# The modules whose kernels are declared with usvplan.plan.jit.kernel.
KERNEL_MODULES = _kernel_modules()


def test_the_kernel_modules_are_found():
    assert {"usvplan.plan.colony.ant", "usvplan.plan.safety.simulate",
            "usvplan.plan.moves"} <= set(KERNEL_MODULES)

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
    module = importlib.import_module(name)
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


# A colony with both heuristic fields and an A* search, in a fresh process, then the number of
# compiled variants of the kernels that other kernels call with a counter starting at 0.
VARIANTS = """
import numpy as np
from usvplan.plan.colony import ant
from usvplan.plan.colony import heuristic
from usvplan.bench.baselines import astar
from usvplan.plan.colony.lfaco import plan_leader
from usvplan.plan.params import AcoParams
from usvplan.types import Cell
occ = np.zeros((6, 8), dtype=np.bool_)
occ[1:5, 3] = True
for kind in ("index", "geodesic"):
    params = AcoParams(ants=4, iterations=2, heuristic=kind, trap_budget=16)
    plan_leader(occ, None, Cell(0, 0), Cell(5, 7), params, rng=1)
astar(occ, Cell(0, 0), Cell(5, 7))
for k in (ant._walk_one, ant._trap_filter, heuristic.heap_push, heuristic.heap_pop):
    print(k.py_func.__name__, len(k.signatures))
"""


@pytest.mark.slow  # compiles the colony's kernels from scratch (about 15 s of CPU)
def test_kernels_called_with_a_zero_counter_compile_once(tmp_path):
    # a fresh cache: callees loaded with a cached caller are not compiled, so not counted
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    done = subprocess.run(
        [sys.executable, "-c", VARIANTS], env=env, capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, done.stderr
    counts = dict(line.split() for line in done.stdout.splitlines())
    # a literal 0 at one call site and a variable at another made two (Literal[int](0), int64)
    assert counts == {"_walk_one": "1", "_trap_filter": "1", "heap_push": "1", "heap_pop": "1"}


# A triangle planned end to end (colony, the paper's followers for F_k, smoothing, the
# simulation) in a fresh process, printing every function numba compiled on the way.
WHOLE_RUN = """
import runpy, sys
from numba.core import event

compiled = set()

class Seen(event.Listener):
    def on_start(self, ev):
        f = getattr(ev.data.get("dispatcher"), "py_func", None)
        if f is not None:
            compiled.add(f"{f.__module__}.{f.__qualname__}")

    def on_end(self, ev):
        pass

event.register("numba:compile", Seen())
sys.argv = ["usvplan", "plan", sys.argv[1], "--fleet", "triangle", "--out", sys.argv[2],
            "--no-figures", "--ants", "8", "--iterations", "3"]
try:
    runpy.run_module("usvplan.cli.main", run_name="__main__")
except SystemExit as stop:
    assert not stop.code, stop.code
print("\\n".join(sorted(compiled)))
"""


@pytest.mark.slow  # compiles every kernel of a fleet run from scratch (about 20 s of CPU)
def test_a_first_run_compiles_no_string_formatting_in_kernels(tmp_path):
    # A slice store (a[:n] = b[:n], out[t] = cur) or np.argsort(kind="mergesort") in a kernel
    # makes numba compile its shape-error messages and a sort: about 5 s of a 25 s first run.
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    grid = str(Path(__file__).parents[1] / "charts" / "paper_20x20.txt")
    done = subprocess.run(
        [sys.executable, "-c", WHOLE_RUN, grid, str(tmp_path / "run")],
        env=env, capture_output=True, text=True, timeout=900,
    )
    assert done.returncode == 0, done.stderr
    compiled = done.stdout.split()
    assert any(name.startswith("usvplan.plan.fleet.followers.") for name in compiled), compiled
    costly = [n for n in compiled if "unicode" in n or "raise_with_shape" in n or "mergesort" in n]
    assert costly == []
