"""The run log carries the current at each simulated vessel (issue 19)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from log_fakes import make_grid, make_plan, make_simulation
from test_export_mcap import read_log

from usvplan.export.log.mcap_log import RunLog, current_topic
from usvplan.plan.safety.flow_field import currents_at


def _write(tmp_path, grid):  # type: ignore[no-untyped-def]
    plan = make_plan(grid)
    sim = make_simulation(plan)
    out = tmp_path / "run.mcap"
    with RunLog.create(out, grid=grid, parameters={}, seed=1, versions={}, chart_path=None,
                       preview_png=None) as log:  # fmt: skip
        log.simulation(sim)
    return sim, read_log(out)


def test_current_at_each_vessel_is_logged(tmp_path) -> None:  # type: ignore[no-untyped-def]
    grid = make_grid()
    cur = np.zeros((grid.rows, grid.cols, 2), dtype=np.float32)
    cur[..., 0] = np.linspace(0.2, 1.0, grid.cols)[None, :]
    grid = replace(grid, current_mps=cur)
    sim, content = _write(tmp_path, grid)
    for trace in sim.traces:
        topic = current_topic(trace.name)
        msgs = [d for s, c, m, d in content["messages"] if c.topic == topic]
        assert msgs, f"no {topic}"
        schema = next(s for s, c, m, d in content["messages"] if c.topic == topic)
        assert schema.name == "usvplan.Current"
        east = [m["east_mps"] for m in msgs]
        want = currents_at(np.asarray(grid.current_mps, dtype=np.float64), trace.xy_m,
                           grid.cell_size_m)[:, 0]  # fmt: skip
        assert all(np.abs(want - e).min() < 1e-9 for e in east)  # the current at a sample
        assert max(east) > 0.2
        assert all(m["speed_mps"] == pytest.approx(abs(m["east_mps"])) for m in msgs)


def test_still_water_logs_no_current(tmp_path) -> None:  # type: ignore[no-untyped-def]
    _, content = _write(tmp_path, make_grid())
    assert not [c for s, c, m, d in content["messages"] if c.topic.endswith("/current")]
