"""Stages after the colony work in a corridor round the route (issue 23).

The same reach is drawn into a small chart and into one padded with a wide margin of
land and far lakes: the route is the same, so the work a stage counts (the fleet route's
fine cells, the chart cells the fence traces) must be too, and so must its result.
"""

from __future__ import annotations

import numpy as np
import pytest
from export_fixtures import CELL_M, make_grid, make_track

from usvplan.export.missions.fence_build import fit_fence
from usvplan.plan.params import FleetParams
from usvplan.plan.track.fleet_route import CorridorWork, formation_route
from usvplan.plan.track.leader_route import leader_route

SMALL, PAD = 10, 130  # the small chart's margin holds the corridor's window; the big one's too


def _reach(pad: int) -> np.ndarray:
    """Land mask of an S-shaped channel 9 cells wide with an island, ``pad`` cells of margin."""
    occ = np.ones((60 + 2 * pad, 160 + 2 * pad), dtype=bool)
    occ[pad + 10:pad + 19, pad + 2:pad + 90] = False  # west arm
    occ[pad + 10:pad + 50, pad + 81:pad + 90] = False  # south through the bend
    occ[pad + 41:pad + 50, pad + 81:pad + 158] = False  # east arm
    occ[pad + 47:pad + 49, pad + 120:pad + 124] = True  # an island in the east arm
    if pad > SMALL:  # far water the route never reaches, that a whole-chart stage would visit
        rr, cc = np.mgrid[: occ.shape[0], : occ.shape[1]]
        far = (rr < pad - 20) | (rr >= pad + 80) | (cc < pad - 20) | (cc >= pad + 180)
        occ[far & (rr % 17 < 11) & (cc % 13 < 8)] = False
    return occ


def _path(pad: int) -> np.ndarray:
    """The colony's cell path down the channel's middle (8-connected)."""
    west = [(14, c) for c in range(4, 85)]
    south = [(r, 85) for r in range(15, 46)]
    east = [(45, c) for c in range(86, 156)]
    return np.array(west + south + east, dtype=np.int64) + pad


def _route(pad: int) -> tuple[np.ndarray, CorridorWork, float]:
    grid = make_grid(occupancy=_reach(pad))
    fleet = FleetParams()
    plain = leader_route(grid, _path(pad), fleet)
    work = CorridorWork()
    route = formation_route(grid, _path(pad), 1.5 * CELL_M, fleet, plain, max_ratio=1.05,
                            work=work)  # fmt: skip
    assert route is not None
    return route.xy_m, work, float(grid.rows * grid.cols)


def test_fleet_route_fine_grid_grows_with_the_route_not_the_chart():
    small_xy, small, small_cells = _route(SMALL)
    big_xy, big, big_cells = _route(PAD)
    assert big_cells > 8 * small_cells
    assert small.grids >= 1 and big.grids == small.grids
    assert big.fine_cells == small.fine_cells
    # fewer fine cells than the small chart has at fine resolution: only the corridor
    assert small.fine_cells < small_cells * 9
    # the same route, moved by the padding (up to the last digits of the frame's shift)
    np.testing.assert_allclose(big_xy - (PAD - SMALL) * CELL_M, small_xy, rtol=0, atol=1e-6)


def _tracks(pad: int):
    grid = make_grid(occupancy=_reach(pad))
    rows = grid.rows
    cells = np.array([[14, 4], [14, 85], [45, 85], [45, 100], [43, 122], [45, 150],
                      [45, 155]]) + pad  # fmt: skip
    xy = [((c + 0.5) * CELL_M, (rows - r - 0.5) * CELL_M) for r, c in cells]
    return grid, [make_track(grid, "leader", "leader", xy, 1.0)]


def test_fence_traces_the_same_pixels_on_a_larger_chart():
    small_grid, small_tracks = _tracks(SMALL)
    big_grid, big_tracks = _tracks(PAD)
    small = fit_fence(small_grid, small_tracks)
    big = fit_fence(big_grid, big_tracks)
    assert small.fence is not None and big.fence is not None
    assert small.traced_cells > 0
    assert big.traced_cells == small.traced_cells
    # (the outline itself is traced finer on a smaller chart: _upsample_factor)


def _brute_clearance_m(grid, xy: np.ndarray) -> float:
    """Least distance from every leg to every land square, no index (grid units, then metres)."""
    from usvplan.frames import xy_m_to_grid_f
    from usvplan.plan.safety.square_distance import segment_square_distances

    pts = xy_m_to_grid_f(xy, grid.rows, grid.cell_size_m)
    rr, cc = np.nonzero(grid.land_fraction >= grid.expansion_rate)
    corners = np.stack([cc, rr], axis=1).astype(np.float64)
    best = np.inf
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        best = min(best, float(segment_square_distances(a, b, corners).min()))
    return best * grid.cell_size_m


def test_clearance_is_exact_when_the_nearest_land_is_beyond_the_index_block():
    from usvplan.plan.safety.checks import min_clearance_m

    occ = np.zeros((200, 220), dtype=bool)
    occ[0, :] = True  # the only land: far above a track in the lake's south
    occ[150:152, 30:32] = True  # a rock near the second track
    grid = make_grid(occupancy=occ)
    rows = grid.rows
    far = np.array([[(20.3 + i) * CELL_M, (rows - 190.7) * CELL_M] for i in range(0, 150, 30)])
    near = np.array([[25.2 * CELL_M, (rows - 148.4) * CELL_M], [40.0 * CELL_M,
                     (rows - 160.1) * CELL_M]])  # fmt: skip
    for xy in (far, near):
        # (the exact search cuts long legs in pieces: the last digit may differ)
        assert min_clearance_m(grid, xy) == pytest.approx(_brute_clearance_m(grid, xy), rel=1e-12)
