"""The run log: official Foxglove schemas, strict JSON, monotonic clocks, always finished."""

from __future__ import annotations

import base64
import json
import logging
import math
import struct
import zlib
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from log_fakes import LAT0, LON0, make_grid, make_history, make_plan, make_simulation
from mcap.reader import make_reader

from usvplan.export.log import foxglove_messages as fm
from usvplan.export.log import mcap_log, values
from usvplan.export.log.chart_outline import obstacle_outlines
from usvplan.export.log.mcap_log import RunLog
from usvplan.export.log.values import fix_topic
from usvplan.export.palette import vessel_rgb
from usvplan.frames import GeoFrame
from usvplan.types import IterationRecord, SimulationResult, VesselTrace

SHARED_SCHEMAS = Path(__file__).resolve().parents[2] / "shared" / "foxglove-jsonschema"
VENDORED = Path(mcap_log.__file__).parent / "foxglove_schemas"


def _reject_constant(name: str) -> float:
    raise AssertionError(f"non-strict JSON constant {name}")


def check_footer(path: Path) -> None:
    """The file ends in a Footer whose summary CRC matches (no Python reader checks it)."""
    data = path.read_bytes()
    assert data[:8] == data[-8:] == b"\x89MCAP0\r\n"
    opcode, length = struct.unpack("<BQ", data[-37:-28])
    assert (opcode, length) == (0x02, 20)  # Footer record
    summary_start, _, summary_crc = struct.unpack("<QQI", data[-28:-8])
    assert 0 < summary_start < len(data)
    assert zlib.crc32(data[summary_start:-12]) == summary_crc


def read_log(path: Path) -> dict:
    """Everything in an MCAP: messages (decoded JSON), schemas, summary, metadata, attachments."""
    check_footer(path)
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        messages = []
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            data = json.loads(message.data, parse_constant=_reject_constant)
            messages.append((schema, channel, message, data))
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = {a.name: a for a in reader.iter_attachments()}
    assert summary is not None, "the file has no summary"
    return {
        "summary": summary,
        "messages": messages,
        "metadata": metadata,
        "attachments": attachments,
    }


def write_full_log(tmp_path: Path, *, geo: bool = True, **kwargs) -> tuple[Path, dict]:
    grid = make_grid(geo=geo)
    plan = make_plan(grid)
    chart = tmp_path / "river.png"
    chart.write_bytes(b"\x89PNG fake chart")
    preview = tmp_path / "river.grid.png"
    preview.write_bytes(b"\x89PNG fake preview")
    out = tmp_path / "run" / "run.mcap"
    with RunLog.create(
        out,
        grid=grid,
        parameters=plan.parameters,
        seed=plan.seed,
        versions={"usvplan": "0.1.0", "numpy": np.__version__},
        chart_path=chart,
        preview_png=preview,
        t0_ns=1_700_000_000_123_456_789,
        **kwargs,
    ) as log:
        for record in plan.convergence:
            log.iteration(record)
            log.log("info", f"iteration {record.iteration}")
        log.fleet_plan(plan)
        log.simulation(make_simulation(plan))
    return out, read_log(out)


@pytest.fixture(scope="module")  # written once; the tests only read it
def full_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    return write_full_log(tmp_path_factory.mktemp("full_log"))


def by_topic(content: dict, topic: str) -> list:
    return [m for m in content["messages"] if m[1].topic == topic]


# --- schemas --------------------------------------------------------------------------------


def test_vendored_schemas_are_the_official_files() -> None:
    if not SHARED_SCHEMAS.is_dir():
        pytest.skip("shared schema folder absent")
    for file in sorted(VENDORED.iterdir()):
        if file.suffix in {".json", ".txt"}:
            assert file.read_bytes() == (SHARED_SCHEMAS / file.name).read_bytes(), file.name
            if file.suffix == ".json":
                assert json.loads(file.read_bytes())["title"] == f"foxglove.{file.stem}"


def _validator(cache: dict, key: object, schema_bytes: bytes):
    if key not in cache:
        schema = json.loads(schema_bytes)
        cls = jsonschema.validators.validator_for(schema)
        cls.check_schema(schema)
        cache[key] = cls(schema)
    return cache[key]


@pytest.mark.slow  # validates every message; the other tests here read each channel
def test_every_message_validates_against_the_official_schema(full_log) -> None:
    _, content = full_log
    seen = set()
    cache: dict = {}
    for schema, channel, _, data in content["messages"]:
        assert schema is not None and schema.encoding == "jsonschema"
        assert channel.message_encoding == "json"
        if schema.name.startswith("foxglove."):
            stem = schema.name.removeprefix("foxglove.")
            assert schema.data == (VENDORED / f"{stem}.json").read_bytes()
            if SHARED_SCHEMAS.is_dir():
                official = (SHARED_SCHEMAS / f"{stem}.json").read_bytes()
                assert schema.data == official
                _validator(cache, ("shared", stem), official).validate(data)
        else:
            assert schema.name == "usvplan.AcoIteration"
        _validator(cache, ("embedded", schema.id), schema.data).validate(data)
        seen.add(schema.name)
    assert seen == {
        "foxglove.Grid",
        "foxglove.GeoJSON",
        "foxglove.SceneUpdate",
        "foxglove.LocationFix",
        "foxglove.FrameTransform",
        "foxglove.Log",
        "usvplan.AcoIteration",
    }


def test_validation_catches_a_broken_message() -> None:
    # The check above can fail: a LocationFix without its covariance is rejected.
    schema = json.loads((VENDORED / "LocationFix.json").read_bytes())
    msg = fm.location_fix(1, "usv", LAT0, LON0, heading_rad=0.0, speed_mps=1.0, rgb=(1, 0, 0))
    jsonschema.validate(msg, schema)
    del msg["position_covariance"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(msg, schema)


def test_log_levels_accept_foxglove_python_and_names() -> None:
    assert [values.foxglove_level(v) for v in (1, 2, 3, 4, 5)] == [1, 2, 3, 4, 5]
    assert values.foxglove_level(logging.INFO) == 2
    assert values.foxglove_level(logging.CRITICAL) == 5
    assert values.foxglove_level("Warning") == 3
    with pytest.raises(ValueError, match="unknown log level"):
        values.foxglove_level("loud")


def test_custom_schema_stays_inside_foxglove_parser_rules() -> None:
    schema = fm.aco_iteration_schema()
    assert schema["type"] == "object"
    for name, prop in schema["properties"].items():
        assert isinstance(prop.get("type"), str), name
        assert "$ref" not in json.dumps(prop)


# --- message content ------------------------------------------------------------------------


def test_times_are_stamps_equal_to_log_times_and_never_decrease(full_log) -> None:
    _, content = full_log
    last: dict[str, int] = {}
    for _, channel, message, data in content["messages"]:
        assert message.log_time == message.publish_time
        assert message.log_time >= last.get(channel.topic, 0), channel.topic
        last[channel.topic] = message.log_time
        stamps = [data["timestamp"]] if "timestamp" in data else []
        for entity in data.get("entities", []):
            stamps.append(entity["timestamp"])
        for s in stamps:
            assert set(s) == {"sec", "nsec"}
            assert isinstance(s["sec"], int) and 0 <= s["nsec"] < 1_000_000_000
            assert s["sec"] * 1_000_000_000 + s["nsec"] == message.log_time


def test_grid_bytes_decode_and_rows_run_from_the_south(full_log) -> None:
    _, content = full_log
    (msg,) = by_topic(content, "/chart/grid")
    data = msg[3]
    raw = base64.b64decode(data["data"], validate=True)
    grid = make_grid()
    rows = len(raw) // data["row_stride"]
    assert len(raw) == grid.rows * data["row_stride"] == rows * data["row_stride"]
    assert data["column_count"] == grid.cols
    assert data["row_stride"] == grid.cols * data["cell_stride"]
    assert data["cell_size"] == {"x": grid.cell_size_m, "y": grid.cell_size_m}
    fields = {f["name"]: f for f in data["fields"]}
    off = fields["occupancy"]["offset"]
    cells = np.frombuffer(raw, dtype=np.uint8).reshape(grid.rows, grid.cols, data["cell_stride"])
    np.testing.assert_array_equal(cells[:, :, off], grid.occupancy[::-1].astype(np.uint8))
    # The speck at grid row 6 (from the top) is Foxglove row rows-1-6 (from the bottom).
    assert cells[grid.rows - 1 - 6, 24, off] == 1 and cells[6, 24, off] == 0


def test_base64_fields_decode(full_log) -> None:
    _, content = full_log
    for schema, _, _, data in content["messages"]:
        official = json.loads(schema.data)
        for key, prop in official.get("properties", {}).items():
            if prop.get("contentEncoding") == "base64":
                base64.b64decode(data[key], validate=True)


def test_convergence_channel_for_the_plot_panel(full_log) -> None:
    _, content = full_log
    history = make_history()
    msgs = [m[3] for m in by_topic(content, "/aco/convergence")]
    assert [m["iteration"] for m in msgs] == [r.iteration for r in history]
    assert msgs[0]["best_index"] == 40.0 and msgs[0]["mean_index"] == 55.0
    assert msgs[0]["arrival_rate"] == pytest.approx(30 / 50)
    assert msgs[0]["best_turns"] == 3 and msgs[0]["dead"] == 5
    assert "best_index" not in msgs[2]  # no ant arrived: left out, not NaN/null
    paths = [m[3] for m in by_topic(content, "/aco/best_path")]
    assert paths[2]["entities"] == [] and paths[2]["deletions"][0]["id"] == "aco/best_path"
    line = paths[0]["entities"][0]["lines"][0]
    # 14 cells with one kink -> thinned to its turning points (ends + 2 corners).
    assert line["type"] == 0 and len(line["points"]) == 4
    assert line["points"][0] == {"x": 15.0, "y": 145.0, "z": 1.0}


def test_iteration_clock_is_synthetic_and_evenly_spaced(full_log) -> None:
    _, content = full_log
    times = [m[2].log_time for m in by_topic(content, "/aco/convergence")]
    t0 = 1_700_000_000_123_456_789
    assert times == [t0 + (k + 1) * 1_000_000_000 for k in range(len(times))]


def test_plan_channels(full_log) -> None:
    _, content = full_log
    (scene,) = by_topic(content, "/plan/scene")
    ids = [e["id"] for e in scene[3]["entities"]]
    assert ids == ["plan/leader", "plan/usv1", "plan/usv 2"]
    (geo,) = by_topic(content, "/plan/geojson")
    doc = json.loads(geo[3]["geojson"])
    lines = [f for f in doc["features"] if f["geometry"]["type"] == "LineString"]
    assert [f["properties"]["name"] for f in lines] == ["leader", "usv1", "usv 2"]
    lon, lat = lines[0]["geometry"]["coordinates"][0]
    assert abs(lon - LON0) < 0.01 and abs(lat - LAT0) < 0.01  # [lon, lat], not [lat, lon]


def test_chart_geojson_outlines(full_log) -> None:
    _, content = full_log
    (msg,) = by_topic(content, "/chart/geojson")
    doc = json.loads(msg[3]["geojson"])
    assert doc["type"] == "FeatureCollection"
    names = [f["properties"]["name"] for f in doc["features"]]
    assert names[:2] == ["chart", "obstacles"]
    polygons = doc["features"][1]["geometry"]["coordinates"]
    assert len(polygons) == len(obstacle_outlines(make_grid().occupancy)) == 4
    for polygon in polygons:
        for k, ring in enumerate(polygon):
            assert ring[0] == ring[-1] and len(ring) >= 5
            x = np.array([p[0] for p in ring])
            y = np.array([p[1] for p in ring])
            area = np.sum(x[:-1] * y[1:] - x[1:] * y[:-1])
            assert (area > 0) == (k == 0)  # RFC 7946: exterior CCW, holes CW
            assert np.all(np.abs(x - LON0) < 0.01) and np.all(np.abs(y - LAT0) < 0.01)
    assert sum(len(p) - 1 for p in polygons) == 1  # the island's pond


def test_simulation_fixes_are_decimated_and_oriented(tmp_path: Path) -> None:
    _, content = write_full_log(tmp_path, fix_rate_hz=2.0)
    plan = make_plan(make_grid())
    for track in plan.tracks:
        fixes = by_topic(content, fix_topic(track.name))
        assert fixes, track.name
        times = np.array([m[2].log_time for m in fixes]) / 1e9
        assert np.all(np.diff(times[:-1]) == pytest.approx(0.5))  # 2 Hz from 10 Hz samples
        fix = fixes[1][3]
        assert fix["frame_id"] == track.name
        assert fix["heading"] == pytest.approx(math.pi / 2)  # east, clockwise from north
        assert fix["velocity"]["x"] == pytest.approx(1.0)
    assert fix_topic("usv 2") == "/fleet/usv_2/fix"
    tfs = [m[3] for m in by_topic(content, "/tf")]
    assert {t["child_frame_id"] for t in tfs} == {"leader", "usv1", "usv 2"}
    assert all(t["parent_frame_id"] == "chart" for t in tfs)
    # The simulation starts where the plan was logged.
    (plan_msg,) = by_topic(content, "/plan/scene")
    assert min(m[2].log_time for m in by_topic(content, "/tf")) == plan_msg[2].log_time


def test_metadata_and_attachments(full_log) -> None:
    _, content = full_log
    run = content["metadata"]["usvplan.run"]
    assert run["seed"] == "7"
    params = json.loads(run["parameters"])
    assert params["ants"] == 50 and params["tau_max"] == "inf"  # strict JSON, no Infinity
    assert json.loads(run["versions"])["usvplan"] == "0.1.0"
    assert json.loads(run["grid"])["crs"] == "EPSG:4326"
    assert content["metadata"]["usvplan.status"]["status"] == "complete"
    att = content["attachments"]
    assert att["river.png"].data == b"\x89PNG fake chart"
    assert att["river.png"].media_type == "image/png"
    assert att["river.grid.png"].data == b"\x89PNG fake preview"


def test_summary_counts_every_message(full_log) -> None:
    _, content = full_log
    stats = content["summary"].statistics
    assert stats.message_count == len(content["messages"])
    assert stats.attachment_count == 2 and stats.metadata_count == 2
    assert len(content["summary"].chunk_indexes) >= 1


def test_non_geo_grid_leaves_out_map_channels(tmp_path: Path) -> None:
    _, content = write_full_log(tmp_path, geo=False)
    topics = {m[1].topic for m in content["messages"]}
    assert "/chart/geojson" not in topics and "/plan/geojson" not in topics
    assert not any(t.startswith("/fleet/") for t in topics)
    assert {"/chart/grid", "/plan/scene", "/tf", "/aco/convergence", "/log"} <= topics


def test_no_nan_anywhere_even_with_non_finite_inputs(tmp_path: Path) -> None:
    grid = make_grid()
    out = tmp_path / "run.mcap"
    t = np.array([0.0, 0.5, np.nan, 1.5, 2.0])
    xy = np.array([[5.0, 50.0], [5.5, 50.0], [6.0, 50.0], [np.nan, 50.0], [7.0, 50.0]])
    trace = VesselTrace("leader", t, xy, np.array([0.0, np.nan, 0.0, 0.0, 0.0]), np.ones(5))
    sim = SimulationResult((trace,), t, np.zeros(5), np.zeros(5), None, 1.0, ())
    bad = IterationRecord(1, float("inf"), float("nan"), None, None, 0, 50, 50)
    with RunLog.create(
        out,
        grid=grid,
        parameters={"x": float("nan"), "arr": np.array([1.0, np.inf])},
        seed=1,
        versions={},
        chart_path=None,
        preview_png=None,
        t0_ns=0,
        fix_rate_hz=0,
    ) as log:
        log.iteration(bad)
        log.simulation(sim)
    content = read_log(out)  # json.loads with parse_constant raising on NaN/Infinity
    conv = by_topic(content, "/aco/convergence")[0][3]
    assert "best_index" not in conv and "mean_index" not in conv
    fixes = by_topic(content, "/fleet/leader/fix")
    assert len(fixes) == 3  # NaN time and NaN position dropped
    assert "heading" not in fixes[1][3]


def test_simulation_messages_are_the_dict_paths_in_time_vessel_sample_order(tmp_path) -> None:
    """Column-wise texts, merged streams: the bytes and order of one dict per message."""
    grid = make_grid()
    t0 = 1_700_000_000_000_000_000
    xy = np.column_stack([np.linspace(20.0, 80.0, 6), np.full(6, 60.0)])
    traces = (
        VesselTrace(
            "leader",
            np.array([0.3, 0.1, -2.0, 0.1 + 1e-10, np.nan, 0.7]),  # unsorted, ties, < 0
            xy,
            np.array([0.5, np.nan, -0.0, 1e-300, 0.0]),  # one short: the last has none
            np.array([1.0, 2.0, np.inf, 0.0, 1.0, 3.0]),
        ),
        VesselTrace(
            "usv 2",
            np.array([0.1, 0.3, 0.0]),
            xy[:3] + [0.0, -5.0],
            np.array([np.pi, 4.0, -1.0]),
            np.full(3, 1.5),
        ),
    )
    sim = SimulationResult(traces, traces[0].t_s, np.zeros(6), np.zeros(6), None, 1.0, ())
    out = tmp_path / "run.mcap"
    with RunLog.create(out, grid=grid, parameters={}, seed=1, versions={}, chart_path=None,
                       preview_png=None, t0_ns=t0, fix_rate_hz=0,
                       max_fixes_per_vessel=0) as log:  # fmt: skip
        log.simulation(sim)
    geo = GeoFrame.for_grid(grid)
    events = sorted(
        (t0 + round(max(0.0, float(t)) * 1e9), k, i)
        for k, trace in enumerate(traces)
        for i, t in enumerate(trace.t_s)
        if math.isfinite(t) and np.isfinite(trace.xy_m[i]).all()
    )
    expected = []
    for t, k, i in events:
        trace = traces[k]
        heading = float(trace.heading_rad[i]) if i < len(trace.heading_rad) else math.nan
        (lat, lon), (x, y) = geo.xy_m_to_latlon(trace.xy_m[i : i + 1])[0], trace.xy_m[i]
        fix = fm.location_fix(t, trace.name, lat, lon, heading_rad=heading,
                              speed_mps=float(trace.speed_mps[i]), rgb=vessel_rgb(k))  # fmt: skip
        expected.append((fix_topic(trace.name), t, fm.dumps(fix)))
        expected.append(("/tf", t, fm.dumps(fm.frame_transform(t, trace.name, x, y, heading))))
    content = read_log(out)
    written = [(c.topic, m.log_time, m.data) for _, c, m, _ in content["messages"]
               if c.topic == "/tf" or c.topic.startswith("/fleet/")]  # fmt: skip
    assert written == expected and len(events) == 8
    sequences = [m.sequence for _, _, m, _ in content["messages"]]
    assert sequences == list(range(len(sequences)))


def test_simulation_refuses_a_log_time_going_backwards(tmp_path) -> None:
    grid = make_grid()
    with RunLog.create(tmp_path / "run.mcap", grid=grid, parameters={}, seed=1, versions={},
                       chart_path=None, preview_png=None, t0_ns=0) as log:  # fmt: skip
        sim = make_simulation(make_plan(grid))
        log.simulation(sim)
        written = log._messages
        log._cursor_ns = 0  # a clock bug: the next simulation would start in the past
        with pytest.raises(RuntimeError, match="goes backwards"):
            log.simulation(sim)
        assert log._messages == written  # refused before anything was written


# --- always finished --------------------------------------------------------------------------


def test_ctrl_c_leaves_a_finished_readable_log(tmp_path: Path) -> None:
    grid = make_grid()
    out = tmp_path / "run.mcap"
    history = make_history()
    with pytest.raises(KeyboardInterrupt):
        with RunLog.create(
            out,
            grid=grid,
            parameters={},
            seed=3,
            versions={},
            chart_path=None,
            preview_png=None,
        ) as log:
            log.iteration(history[0])
            log.iteration(history[1])
            raise KeyboardInterrupt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]  # no temp file left
    content = read_log(out)
    assert content["summary"].statistics.message_count == len(content["messages"])
    assert len(by_topic(content, "/aco/convergence")) == 2
    status = content["metadata"]["usvplan.status"]
    assert status["status"] == "interrupted" and "KeyboardInterrupt" in status["error"]
    assert "run stopped" in by_topic(content, "/log")[-1][3]["message"]
    with pytest.raises(RuntimeError, match="closed"):
        log.iteration(history[2])


def test_exception_mid_run_is_recorded_as_failed(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    with pytest.raises(ZeroDivisionError):
        with RunLog.create(
            out,
            grid=make_grid(),
            parameters={},
            seed=3,
            versions={},
            chart_path=tmp_path / "missing.png",
            preview_png=None,
        ) as log:
            log.iteration(make_history()[0])
            _ = 1 / 0
    content = read_log(out)
    assert content["metadata"]["usvplan.status"]["status"] == "failed"
    assert content["attachments"] == {}
    messages = [m[3]["message"] for m in by_topic(content, "/log")]
    assert any("missing.png: not attached" in m for m in messages)


def test_failure_while_creating_leaves_nothing(tmp_path: Path, monkeypatch) -> None:
    def boom(*_args, **_kwargs):
        raise RuntimeError("grid encoder failed")

    monkeypatch.setattr(fm, "grid_message", boom)
    with pytest.raises(RuntimeError, match="grid encoder"):
        RunLog.create(
            tmp_path / "run.mcap",
            grid=make_grid(),
            parameters={},
            seed=1,
            versions={},
            chart_path=None,
            preview_png=None,
        )
    assert list(tmp_path.iterdir()) == []


def test_file_appears_only_when_closed(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    log = RunLog.create(
        out,
        grid=make_grid(),
        parameters={},
        seed=1,
        versions={},
        chart_path=None,
        preview_png=None,
    )
    assert not out.exists()
    log.close()
    log.close()  # idempotent
    assert out.exists() and read_log(out)["summary"] is not None


# --- size --------------------------------------------------------------------------------------


@pytest.mark.slow  # a full-size log
def test_483_grid_50_iterations_and_a_long_simulation_stay_under_20_mb(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    n = 483
    rows = np.arange(n)[:, None]
    cols = np.arange(n)[None, :]
    centre = n / 2 + 60 * np.sin(cols / 40.0)
    occ = np.abs(rows - centre) > 90  # a meandering river
    occ |= rng.random((n, n)) < 0.01  # specks
    land = occ.astype(np.float32)
    from usvplan.types import GeoRef, Grid

    dlon = 5.0 / (111_320.0 * math.cos(math.radians(LAT0)))
    grid = Grid(
        occ,
        land,
        np.zeros_like(occ),
        5.0,
        5.0,
        0.5,
        0.0,
        GeoRef("EPSG:4326", (LON0, dlon, 0.0, LAT0, 0.0, -5.0 / 110_860.0)),
        "big.png",
        "0" * 64,
    )
    # Long wiggly ant paths: 3000 cells, a turn at almost every step.
    steps = np.array([[0, 1], [1, 1], [-1, 1], [1, 0], [-1, 0]])
    history = []
    for k in range(50):
        walk = np.cumsum(steps[rng.integers(0, len(steps), 3000)], axis=0) + [n // 2, 0]
        walk = np.clip(walk, 0, n - 1)
        history.append(IterationRecord(k, 3000.0 - k, 3500.0, 2900.0, 1500, 40, 10, 50, walk))

    def fleet(t: np.ndarray, speed: float) -> SimulationResult:
        traces = tuple(
            VesselTrace(
                f"usv{i}",
                t,
                np.stack([t * speed, np.full_like(t, 1200.0 + 10 * i)], axis=1),
                np.zeros_like(t),
                np.full_like(t, speed),
            )
            for i in range(3)
        )
        return SimulationResult(traces, t, np.zeros_like(t), np.full_like(t, 10.0), 10.0, 5.0, ())

    out = tmp_path / "run.mcap"
    with RunLog.create(
        out, grid=grid, parameters={}, seed=0, versions={}, chart_path=None, preview_png=None
    ) as log:
        for record in history:
            log.iteration(record)
        log.simulation(fleet(np.arange(0.0, 600.0, 0.01), 3.0))  # 60 000 samples a vessel
        log.simulation(fleet(np.arange(0.0, 22_500.0, 0.38), 0.1))  # a 6 h run, 59 000 samples
    size = out.stat().st_size
    assert size <= 20 * 1024 * 1024, size
    with out.open("rb") as f:
        summary = make_reader(f).get_summary()
    topics = {c.id: c.topic for c in summary.channels.values()}
    counts = {topics[k]: v for k, v in summary.statistics.channel_message_counts.items()}
    assert counts["/aco/best_path"] == counts["/aco/convergence"] == 50
    for i in range(3):
        # Both runs are capped at 5000 positions a vessel (600 s at 10 Hz would be 6001).
        assert 2 * 5000 <= counts[f"/fleet/usv{i}/fix"] <= 2 * 5001


def test_footer_check_rejects_an_unfinished_file(tmp_path: Path) -> None:
    # What a crash without finish() leaves: header only, no summary, no footer.
    from mcap.writer import Writer

    path = tmp_path / "crashed.mcap"
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        channel = writer.register_channel("/x", "json", 0)
        writer.add_message(channel, 1, b"{}", 1)
    with pytest.raises(AssertionError):
        check_footer(path)
