"""The formation's figures where the water had room for it (issue 20).

Where the water is narrower than the formation the fleet sails single file by
design, so a crew judges the formation where it could be held: the share of the
voyage out of formation there (0 expected) and the formation error's mean and
max over that time, beside the whole voyage's
(:func:`usvplan.plan.fleet.checks.formation_figures`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.fleet.checks import tick_weights_s, time_mean
from usvplan.plan.fleet.stage import FleetContext, FleetMotion
from usvplan.plan.fleet.track_followers import CLEARANCE_MARGIN_CELLS
from usvplan.plan.track.clearance import room_mask
from usvplan.plan.track.fleet_route import route_window

__all__ = ["room_figures", "room_ticks"]


def room_ticks(ctx: FleetContext, motion: FleetMotion) -> NDArray[np.bool_]:
    """(ticks, followers): the water had room there for the formation (issue 20).

    The leader's cell has room for the formation's width and the clearance its
    followers keep (:func:`usvplan.plan.track.clearance.room_mask`), and so had its cell where
    the leader was the follower's depth behind (eq. 19's slot, along the
    leader's track): not, say, a follower still in a narrows behind a leader
    already out of it. It is the water's width, not where the leader's line put
    the slot. Elsewhere the water is narrower than the formation and single
    file is the plan.
    """
    followers = ctx.formation.followers
    side = max(abs(s.distance * math.sin(s.angle_rad)) for s in followers)
    # the formation's width and the clearance its followers' slots are held to
    half_cells = (side * ctx.setup.spacing_m / ctx.setup.cell_m
                  + ctx.fleet.track_clearance_cells + CLEARANCE_MARGIN_CELLS)  # fmt: skip
    lead = np.asarray(motion.cells_rc, dtype=np.int64)[:, 0]
    # only the block round the voyage (issue 23); its cut edges lie beyond what the room sees
    window = route_window(ctx.grid.occupancy.shape, lead, half_cells)
    roomy = room_mask(ctx.grid.occupancy[window.slices], half_cells)
    has_room = roomy[lead[:, 0] - window.r0, lead[:, 1] - window.c0].astype(np.float64)
    track = motion.timed[0]
    t = motion.tick_times_s
    xy = np.stack([np.interp(t, track.t_s, track.xy_m[:, k]) for k in (0, 1)], axis=-1)
    s_m = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    depth_m = [max(0.0, f.distance * math.cos(f.angle_rad)) * ctx.setup.spacing_m
               for f in followers]  # fmt: skip
    behind = np.stack([np.interp(s_m - d, s_m, has_room) for d in depth_m], axis=1)
    return np.asarray((has_room[:, None] == 1.0) & (behind == 1.0), dtype=bool)


def room_figures(ctx: FleetContext, motion: FleetMotion) -> dict[str, float | None]:
    """The formation's figures where the water had room for it (:func:`room_ticks`).

    Of the voyage's time: ``room_time_share``, the share with room, and
    ``out_of_formation_share_with_room``, the share followers are off their slot
    by more than the tolerance with room (0 is what a crew expects). Over the
    time with room only: ``formation_error_mean_with_room_m`` and
    ``formation_error_max_with_room_m`` (None when the water never had room).
    """
    err = motion.formation_error_m
    if err.size == 0 or not ctx.formation.followers:
        return {"room_time_share": 1.0, "out_of_formation_share_with_room": 0.0,
                "formation_error_mean_with_room_m": 0.0,
                "formation_error_max_with_room_m": 0.0}  # fmt: skip
    err = err.reshape(err.shape[0], -1)
    room = room_ticks(ctx, motion)
    t = motion.tick_times_s
    w = tick_weights_s(t)[:, None] * room
    return {
        "room_time_share": time_mean(room, t),
        "out_of_formation_share_with_room": time_mean((err > ctx.setup.tolerance_m) & room, t),
        "formation_error_mean_with_room_m": (
            float((w * err).sum() / w.sum()) if room.any() else None
        ),  # fmt: skip
        "formation_error_max_with_room_m": float(err[room].max()) if room.any() else None,
    }
