"""Baselines: A* against the Moving AI optima, Theta*, the classic ACA; dead-end peeling."""

from __future__ import annotations

import heapq
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.bench.baselines import AcaParams, astar, plan_aca, theta_star
from usvplan.errors import PlanningError
from usvplan.plan.colony.heuristic import dead_end_cells
from usvplan.plan.moves import (
    DIRECTIONS_RC,
    STEP_LENGTH,
    first_blocked_segment,
    move_allowed,
    path_length_cells,
)
from usvplan.types import Cell

MOVINGAI = [
    Path(__file__).resolve().parents[1] / "charts" / "movingai",
    Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "movingai",
]


def _movingai_dir() -> Path:
    for d in MOVINGAI:
        if (d / "arena.map").is_file():
            return d
    pytest.skip("Moving AI benchmark files not found")


def _read_map(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    rows = [ln.strip() for ln in lines[lines.index("map") + 1 :] if ln.strip()]
    return np.array([[ch not in ".GS" for ch in row] for row in rows])


def _scen(path: Path, count: int) -> list[tuple[Cell, Cell, float]]:
    rows = [ln.split("\t") for ln in path.read_text().splitlines()[1:] if ln.strip()]
    picks = np.linspace(0, len(rows) - 1, count).astype(int)
    out = []
    for i in picks:
        sx, sy, gx, gy = (int(v) for v in rows[i][4:8])
        out.append((Cell(sy, sx), Cell(gy, gx), float(rows[i][8])))
    return out


def _dijkstra_len(occ: np.ndarray, blocked: np.ndarray, s: tuple, g: tuple) -> float:
    """Plain 8-grid Dijkstra, corner rule on ``occ``, ``blocked`` cells never entered."""
    dist = {s: 0.0}
    pq = [(0.0, s)]
    coord = np.zeros_like(occ)
    while pq:
        d, (r, c) = heapq.heappop(pq)
        if (r, c) == g:
            return d
        if d > dist[(r, c)]:
            continue
        for k in range(8):
            if not move_allowed(occ, coord, r, c, k, False):
                continue
            nxt = (r + int(DIRECTIONS_RC[k, 0]), c + int(DIRECTIONS_RC[k, 1]))
            if blocked[nxt]:
                continue
            nd = d + float(STEP_LENGTH[k])
            if nd < dist.get(nxt, math.inf):
                dist[nxt] = nd
                heapq.heappush(pq, (nd, nxt))
    return math.inf


@pytest.mark.parametrize(("name", "count"), [("arena", 40), ("Berlin_0_256", 15)])
def test_astar_equals_movingai_optimum(name: str, count: int) -> None:
    d = _movingai_dir()
    occ = _read_map(d / f"{name}.map")
    for start, goal, optimum in _scen(d / f"{name}.map.scen", count):
        path = astar(occ, start, goal)
        assert path is not None
        assert path.start == start and path.end == goal
        # arena's file rounds sqrt(2) to five digits
        assert path_length_cells(path.cells_rc) == pytest.approx(optimum, abs=1e-4 * optimum)
        th = theta_star(occ, start, goal)
        assert th is not None
        assert th.length_cells <= path_length_cells(path.cells_rc) + 1e-9


@pytest.mark.slow
def test_astar_equals_movingai_optimum_maze() -> None:
    d = _movingai_dir()
    occ = _read_map(d / "maze512-32-9.map")
    for start, goal, optimum in _scen(d / "maze512-32-9.map.scen", 8):
        path = astar(occ, start, goal)
        assert path_length_cells(path.cells_rc) == pytest.approx(optimum, abs=1e-6 * optimum)


def test_astar_hand_checked_and_no_corner_cut() -> None:
    occ = np.array([[0, 1], [1, 0]], dtype=bool)
    assert astar(occ, Cell(0, 0), Cell(1, 1)) is None  # only a corner cut would connect them
    occ = np.zeros((3, 4), dtype=bool)
    occ[0:2, 1] = True
    path = astar(occ, Cell(0, 0), Cell(0, 2))
    # around the wall; every diagonal there would cut a corner of (1, 1): 6 orthogonal steps
    assert path_length_cells(path.cells_rc) == 6.0
    assert path.cells_rc.tolist() == [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [1, 2], [0, 2]]
    with pytest.raises(PlanningError, match="obstacle"):
        astar(occ, Cell(0, 1), Cell(0, 2))


def test_theta_star_any_angle_and_line_of_sight() -> None:
    occ = np.zeros((7, 7), dtype=bool)
    occ[1:6, 3] = True
    th = theta_star(occ, Cell(3, 0), Cell(3, 6))
    pts = th.points_rc_f
    assert tuple(pts[0]) == (3.5, 0.5) and tuple(pts[-1]) == (3.5, 6.5)
    # every leg clears obstacles, corners included (points given as col_f, row_f)
    assert first_blocked_segment(occ, pts[:, ::-1]) is None
    assert th.length_cells == pytest.approx(np.hypot(*np.diff(pts, axis=0).T).sum())
    a = astar(occ, Cell(3, 0), Cell(3, 6))
    assert th.length_cells < path_length_cells(a.cells_rc)
    assert theta_star(np.array([[0, 1], [1, 0]], dtype=bool), Cell(0, 0), Cell(1, 1)) is None


def test_aca_finds_a_path_deterministically() -> None:
    occ = np.zeros((10, 10), dtype=bool)
    occ[2:8, 4] = True
    params = AcaParams(ants=10, iterations=8)
    a = plan_aca(occ, Cell(5, 0), Cell(5, 9), params, rng=2)
    b = plan_aca(occ, Cell(5, 0), Cell(5, 9), params, rng=2)
    assert a.cells is not None
    np.testing.assert_array_equal(a.cells.cells_rc, b.cells.cells_rc)
    assert a.best_index == pytest.approx(a.length_cells)  # classic objective: length only
    assert a.length_cells >= path_length_cells(astar(occ, Cell(5, 0), Cell(5, 9)).cells_rc)


def test_aca_defaults_are_table_2_row_1() -> None:
    p = AcaParams()
    assert (p.ants, p.iterations, p.alpha, p.beta, p.evaporation, p.deposit) == (
        50, 50, 1.0, 7.0, 0.3, 10.0,
    )  # fmt: skip


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 100_000), density=st.floats(0.05, 0.4))
def test_dead_end_peeling_keeps_the_shortest_route(seed: int, density: float) -> None:
    rng = np.random.default_rng(seed)
    occ = rng.random((10, 12)) < density
    s, g = (0, 0), (9, 11)
    occ[s] = occ[g] = False
    closed = dead_end_cells(occ, np.zeros_like(occ), s, g, use_coordination=False)
    assert not closed[s] and not closed[g]
    assert not (closed & occ).any()
    before = _dijkstra_len(occ, np.zeros_like(occ), s, g)
    after = _dijkstra_len(occ, closed, s, g)
    assert after == pytest.approx(before) or (math.isinf(before) and math.isinf(after))
    # every closed cell has at most one open neighbour left, or leads only to closed cells
    open_ = ~occ & ~closed
    for r, c in zip(*np.nonzero(closed), strict=True):
        n_open = 0
        for k in range(8):
            if move_allowed(occ, np.zeros_like(occ), int(r), int(c), k, False):
                rr, cc = r + DIRECTIONS_RC[k, 0], c + DIRECTIONS_RC[k, 1]
                n_open += bool(open_[rr, cc])
        assert n_open <= 1
