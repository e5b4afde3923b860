import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from usvplan.plan.moves import (
    DIRECTIONS_RC,
    cells_in_sight,
    count_turns,
    first_blocked_segment,
    move_allowed,
    path_length_cells,
    segment_clear_f,
)


def test_even_directions_are_orthogonal():
    for k, (dr, dc) in enumerate(DIRECTIONS_RC):
        assert (abs(dr) + abs(dc) == 1) == (k % 2 == 0)


def test_no_corner_cutting():
    occ = np.zeros((3, 3), bool)
    occ[0, 1] = True
    coord = np.zeros_like(occ)
    # from (1, 0) north-east to (0, 1) is blocked (target); from (1,0) NE would cut (0,0)-(1,1)?
    assert not move_allowed(occ, coord, 1, 1, 7, False)  # NW from (1,1) passes (0,1)
    assert move_allowed(occ, coord, 1, 1, 3, False)  # SE is open


def test_coordination_rule_blocks_diagonal_into_th():
    occ = np.zeros((4, 4), bool)
    coord = np.zeros_like(occ)
    coord[1, 1] = coord[2, 2] = True
    assert not move_allowed(occ, coord, 1, 1, 3, True)
    assert move_allowed(occ, coord, 1, 1, 3, False)
    coord[1, 2] = True
    assert move_allowed(occ, coord, 1, 1, 2, True)  # orthogonal may enter T^h


def test_segment_touching_a_corner_is_blocked():
    occ = np.zeros((3, 3), bool)
    occ[1, 1] = True
    # passes exactly through the corner (1, 1) of the obstacle square [1,2]x[1,2]
    assert not segment_clear_f(occ, 0.0, 2.0, 2.0, 0.0)
    assert not segment_clear_f(occ, 0.5, 1.0, 2.5, 1.0)  # runs along its top edge at y=1
    assert segment_clear_f(occ, 0.5, 0.5, 2.5, 0.5)
    assert not cells_in_sight(occ, (0, 0), (2, 2))


def test_leaving_the_grid_is_blocked():
    occ = np.zeros((2, 2), bool)
    assert first_blocked_segment(occ, [[0.5, 0.5], [2.5, 0.5]]) == 0
    assert first_blocked_segment(occ, [[0.5, 0.5], [1.5, 1.5], [1.5, 0.5]]) is None


@given(
    st.lists(st.tuples(st.integers(0, 7), st.integers(0, 7)), min_size=1, max_size=6),
    st.floats(0.01, 7.99), st.floats(0.01, 7.99), st.floats(0.01, 7.99), st.floats(0.01, 7.99),
)
def test_segment_test_agrees_with_dense_sampling(blocked, c0, r0, c1, r1):
    occ = np.zeros((8, 8), bool)
    for r, c in blocked:
        occ[r, c] = True
    t = np.linspace(0, 1, 4001)
    xs, ys = c0 + t * (c1 - c0), r0 + t * (r1 - r0)
    hit = occ[np.clip(np.floor(ys).astype(int), 0, 7), np.clip(np.floor(xs).astype(int), 0, 7)]
    clear = segment_clear_f(occ, c0, r0, c1, r1)
    if hit.any():  # sampling found a blocked point: the exact test must agree
        assert not clear


def test_length_and_turns():
    cells = [[0, 0], [0, 1], [1, 2], [2, 3], [2, 4]]
    assert abs(path_length_cells(cells) - (2 + 2 * np.sqrt(2))) < 1e-12
    assert count_turns(cells) == 2
    assert count_turns([[0, 0], [0, 0], [0, 1], [0, 2]]) == 0
