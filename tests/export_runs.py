"""Build run folders for the check and upload tests, as ``usvplan plan`` lays them out."""

from __future__ import annotations

from pathlib import Path

from export_fixtures import channel_tracks, make_grid, make_plan, make_track

from usvplan.chart.store import save_grid
from usvplan.export.missions.fence import MAX_FENCE_ITEMS
from usvplan.export.missions.fence_build import fit_fence
from usvplan.export.missions.write import write_missions
from usvplan.export.summary import write_summary
from usvplan.types import FleetPlan, Grid


def write_run(run_dir: Path, grid: Grid, plan: FleetPlan, *,
              max_items: int = MAX_FENCE_ITEMS) -> Path:
    run_dir.mkdir(parents=True, exist_ok=True)
    save_grid(grid, run_dir / "grid.npz")
    if grid.georef is None:
        write_summary(run_dir, grid, plan)
        write_missions(run_dir, grid, plan)
        return run_dir
    fence = fit_fence(grid, plan.tracks, max_items=max_items)
    write_summary(run_dir, grid, plan, fence=fence.record())
    write_missions(run_dir, grid, plan, fence=fence)
    return run_dir


def geo_run(tmp_path: Path, *, min_separation_m: float = 20.0) -> Path:
    grid = make_grid()
    return write_run(tmp_path / "run", grid,
                     make_plan(channel_tracks(grid), min_separation_m=min_separation_m))


def text_run(tmp_path: Path) -> Path:
    grid = make_grid(geo=False)
    a = make_track(grid, "leader", "leader", [(2.5, 14.5), (27.5, 14.5)], 1.0)
    b = make_track(grid, "f1", "follower", [(2.5, 5.5), (27.5, 5.5)], 1.0)
    return write_run(tmp_path / "textrun", grid, make_plan((a, b), min_separation_m=3.0))
