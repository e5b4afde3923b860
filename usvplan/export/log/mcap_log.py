"""The run log: one MCAP file per run that the Foxglove app opens as it is.

Channels (JSON messages; schemas are Foxglove's official JSON Schemas under
their official names, vendored in ``foxglove_schemas/``):

=====================  ======================  ==========================================
topic                  schema                  contents
=====================  ======================  ==========================================
/chart/grid            foxglove.Grid           the chart in frame ``chart`` (once)
/chart/geojson         foxglove.GeoJSON        chart bounds and obstacle outlines, [lon, lat]
/aco/best_path         foxglove.SceneUpdate    each iteration's best leader path
/aco/convergence       usvplan.AcoIteration    each iteration's figures (Plot panel)
/plan/scene            foxglove.SceneUpdate    every vessel's final track, raw and smoothed
/plan/geojson          foxglove.GeoJSON        every vessel's final track, [lon, lat]
/fleet/VESSEL/fix      foxglove.LocationFix    simulated positions (Map panel)
/fleet/VESSEL/current  usvplan.Current         the current at the vessel (grids with one)
/tf                    foxglove.FrameTransform ``chart`` -> VESSEL at the same instants
/log                   foxglove.Log            planner messages
=====================  ======================  ==========================================

plus the metadata record ``usvplan.run`` (parameters, seed, versions, grid),
``usvplan.status`` (complete / interrupted / failed), and the source chart and
grid preview as attachments. Geographic channels are written only for a
geo-referenced grid.

Clock: the chart is logged at ``t0``; iteration ``k`` (the k-th call) at
``t0 + k * iteration_step_s``; the final plan one step after the last iteration,
and the simulation from there on, at the simulated times. Log messages carry
the current point of that clock. Message ``timestamp`` fields equal their log
times, so no channel's log time ever decreases.

The file is written under a temporary name beside the target and renamed when
closed, also when the run stops on an exception or Ctrl-C: the result is always
a finished MCAP (summary, indexes, footer) of what was logged so far.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import mimetypes
import time
import types
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, BinaryIO, Self

import numpy as np
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer
from numpy.typing import NDArray

from usvplan import __version__
from usvplan.export.log import foxglove_messages as fm
from usvplan.export.log.geojson import chart_features, feature, lonlat
from usvplan.export.log.values import (
    decimate_indices,
    fix_topic,
    foxglove_level,
    strict_json_text,
)
from usvplan.export.palette import vessel_hex, vessel_rgb
from usvplan.fileio import atomic_output
from usvplan.frames import GeoFrame
from usvplan.plan.safety.flow_field import currents_at, grid_current
from usvplan.types import FleetPlan, Grid, IterationRecord, SimulationResult, VesselTrace

LOGGER = logging.getLogger(__name__)

TOPIC_GRID = "/chart/grid"
TOPIC_CHART_GEOJSON = "/chart/geojson"
TOPIC_BEST_PATH = "/aco/best_path"
TOPIC_CONVERGENCE = "/aco/convergence"
TOPIC_PLAN_SCENE = "/plan/scene"
TOPIC_PLAN_GEOJSON = "/plan/geojson"
TOPIC_TF = "/tf"
TOPIC_LOG = "/log"
BEST_PATH_ID = "aco/best_path"
CURRENT_SCHEMA = "usvplan.Current"


def current_topic(vessel: str) -> str:
    """The topic of the current at a vessel: ``/fleet/VESSEL/current``."""
    return fix_topic(vessel).removesuffix("/fix") + "/current"


def _current_schema() -> fm.Json:
    """JSON Schema of ``usvplan.Current``: the water's velocity at a vessel (Plot panel)."""
    number = {"type": "number"}
    return {
        "title": CURRENT_SCHEMA,
        "description": "The current at the simulated vessel's position (the grid's current, "
        "bilinear between cell centres), m/s",
        "type": "object",
        "properties": {
            "timestamp": {"type": "object", "title": "time", "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}},
            "east_mps": number | {"description": "Current toward the east, m/s"},
            "north_mps": number | {"description": "Current toward the north, m/s"},
            "speed_mps": number | {"description": "Current speed, m/s"},
        },
    }  # fmt: skip

_NS = 1_000_000_000
#: The encoder of :func:`usvplan.export.log.foxglove_messages.dumps`, built once (a run
#: writes tens of thousands of messages; ``json.dumps`` with options builds one each call).
_ENCODER = json.JSONEncoder(allow_nan=False, separators=(",", ":"))


class RunLog:
    """A run's MCAP log, open for writing; use :meth:`create` (a context manager).

    Examples
    --------
    A run that stops early still leaves a finished file::

        with RunLog.create(out / "run.mcap", grid=grid, parameters=params, seed=seed,
                           versions=versions, chart_path=None, preview_png=None) as log:
            for record in history:
                log.iteration(record)
            log.fleet_plan(plan)
            log.simulation(sim)
    """

    def __init__(
        self,
        path: Path,
        output: contextlib.AbstractContextManager[BinaryIO],
        stream: BinaryIO,
        grid: Grid,
        t0_ns: int,
        iteration_step_ns: int,
        fix_rate_hz: float,
        max_fixes_per_vessel: int,
    ) -> None:
        self._path = path
        self._output = output
        self._writer = Writer(stream, compression=CompressionType.ZSTD)
        self._grid = grid
        self._t0_ns = t0_ns
        self._cursor_ns = t0_ns
        self._step_ns = iteration_step_ns
        self._fix_rate_hz = fix_rate_hz
        self._max_fixes = max_fixes_per_vessel
        self._geo: GeoFrame | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._last_ns: dict[str, int] = {}
        self._messages = 0
        self._iterations = 0
        self._status = "complete"
        self._error = ""
        self._closed = False

    # --- creation -----------------------------------------------------------------------------

    @classmethod
    def create(
        cls,
        path: str | Path,
        *,
        grid: Grid,
        parameters: dict[str, object],
        seed: int,
        versions: dict[str, str],
        chart_path: Path | None,
        preview_png: Path | None,
        t0_ns: int | None = None,
        iteration_step_s: float = 1.0,
        fix_rate_hz: float = 10.0,
        max_fixes_per_vessel: int = 5000,
    ) -> RunLog:
        """Open ``path`` and log the chart, the run's metadata and attachments.

        Parameters
        ----------
        path : str or Path
            The MCAP file to write (e.g. ``missions/RUN/run.mcap``); replaced when closed.
        grid : Grid
            The planning grid; logged as ``foxglove.Grid`` and, when geo-referenced,
            as ``foxglove.GeoJSON`` outlines.
        parameters : dict
            All run parameters (recorded as JSON in metadata ``usvplan.run``).
        seed : int
            The random seed of the run.
        versions : dict of str
            Versions of usvplan and its libraries.
        chart_path, preview_png : Path or None
            The source chart and the grid preview PNG, attached when given. A file
            that cannot be read is reported on ``/log`` and skipped.
        t0_ns : int, optional
            Start of the log's clock, nanoseconds since the Unix epoch (default: now).
        iteration_step_s : float
            Clock step per logged iteration, seconds (> 0).
        fix_rate_hz : float
            Highest rate of logged simulated positions per vessel, Hz (<= 0: no limit).
        max_fixes_per_vessel : int
            At most this many positions per vessel and simulation (<= 0: no limit):
            a long run is logged at a lower rate, all vessels at the same instants.
            The default keeps a 483 x 483 run far under 20 MB (about 40 bytes per
            compressed position message).

        Raises
        ------
        OutputError
            When the folder cannot be written.
        ValueError
            When ``t0_ns`` is negative or ``iteration_step_s`` is not positive.
        """
        start = time.time_ns() if t0_ns is None else int(t0_ns)
        if start < 0:
            raise ValueError(f"t0_ns must be >= 0, got {t0_ns}")
        if not (math.isfinite(iteration_step_s) and iteration_step_s > 0):
            raise ValueError(f"iteration_step_s must be > 0, got {iteration_step_s}")
        target = Path(path)
        output = atomic_output(target)
        stream = output.__enter__()
        try:
            log = cls(
                target,
                output,
                stream,
                grid,
                start,
                round(iteration_step_s * _NS),
                fix_rate_hz,
                max_fixes_per_vessel,
            )
            log._start(parameters, seed, versions, chart_path, preview_png)
        except BaseException as exc:
            output.__exit__(type(exc), exc, exc.__traceback__)
            raise
        return log

    def _start(
        self,
        parameters: dict[str, object],
        seed: int,
        versions: dict[str, str],
        chart_path: Path | None,
        preview_png: Path | None,
    ) -> None:
        """Write the header, the chart, the metadata and the attachments."""
        grid = self._grid
        self._writer.start(profile="", library=f"usvplan {__version__}")
        self._write_bytes(TOPIC_GRID, "foxglove.Grid", self._t0_ns,
                          fm.grid_message_json(grid, self._t0_ns, _ENCODER.encode))  # fmt: skip
        self.log(
            "info",
            f"chart {grid.source_name}: {grid.rows} x {grid.cols} cells of "
            f"{grid.cell_size_m:g} m, {int(grid.occupancy.sum())} obstacle cells",
        )
        if grid.georef is not None:
            try:
                self._geo = GeoFrame.for_grid(grid)
            except ValueError as exc:
                self.log("warning", f"no map channels: {exc}")
        else:
            self.log("info", "the chart has no geo-reference: map channels are left out")
        if self._geo is not None:
            self._write(
                TOPIC_CHART_GEOJSON,
                "foxglove.GeoJSON",
                self._t0_ns,
                fm.geojson_message(chart_features(self._grid, self._geo)),
            )
        meta = {
            "seed": str(int(seed)),
            "parameters": strict_json_text(parameters),
            "versions": strict_json_text(versions),
            "grid": strict_json_text(_grid_meta(grid)),
            "t0_ns": str(self._t0_ns),
        }
        meta |= {f"parameter.{k}": strict_json_text(v) for k, v in parameters.items()}
        meta |= {f"version.{k}": str(v) for k, v in versions.items()}
        self._writer.add_metadata("usvplan.run", meta)
        for file in (chart_path, preview_png):
            if file is not None:
                self._attach(Path(file))

    def _attach(self, file: Path) -> None:
        """Attach a file; an unreadable one is reported on ``/log`` and skipped."""
        try:
            data = file.read_bytes()
            mtime_ns = file.stat().st_mtime_ns
        except OSError as exc:
            self.log("warning", f"{file}: not attached ({exc.strerror or exc})")
            return
        media = mimetypes.guess_type(file.name)[0]
        if media is None:
            media = (
                "text/plain"
                if file.suffix.lower() in {".map", ".txt"}
                else ("application/octet-stream")
            )
        self._writer.add_attachment(
            create_time=max(0, mtime_ns),
            log_time=self._t0_ns,
            name=file.name,
            media_type=media,
            data=data,
        )

    # --- public logging -----------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """The file the log is written to (it appears when the log is closed)."""
        return self._path

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    def iteration(self, record: IterationRecord) -> None:
        """Log one colony iteration: its best leader path and its convergence figures.

        The path is drawn through its turning points only (same line, fewer points).
        An iteration in which no ant arrived deletes the previous best path.
        """
        self._check_open()
        self._cursor_ns += self._step_ns
        t = self._cursor_ns
        self._iterations += 1
        cells = record.best_cells_rc
        if cells is not None and len(cells) > 0:
            z = 0.1 * self._grid.cell_size_m
            line = fm.line_strip(
                fm.path_xy_m(cells, self._grid), vessel_rgb(0), thickness_px=3.0, z_m=z
            )
            meta = {"iteration": str(record.iteration)}
            if record.best_index is not None and math.isfinite(record.best_index):
                meta["best_index"] = f"{record.best_index:.6g}"
            update = fm.scene_update(
                t, entities=[fm.scene_entity(BEST_PATH_ID, t, lines=[line], metadata=meta)]
            )
        else:
            update = fm.scene_update(t, delete_ids=[BEST_PATH_ID])
        self._write(TOPIC_BEST_PATH, "foxglove.SceneUpdate", t, update)
        self._write(TOPIC_CONVERGENCE, fm.AcoIterationSchemaName, t, fm.aco_iteration(record, t))

    def fleet_plan(self, plan: FleetPlan) -> None:
        """Log every vessel's final track (raw cells and smoothed) in 3D and on the map."""
        self._check_open()
        self._cursor_ns += self._step_ns
        t = self._cursor_ns
        grid = self._grid
        z = 0.2 * grid.cell_size_m
        entities = []
        features = []
        for i, track in enumerate(plan.tracks):
            rgb = vessel_rgb(i)
            raw_xy = fm.path_xy_m(track.cells.cells_rc, grid)
            smooth = fm.line_strip(track.track_xy_m, rgb, thickness_px=3.0, z_m=z)
            raw = fm.line_strip(raw_xy, rgb, thickness_px=1.5, z_m=z, alpha=0.45)
            label = fm.text_label(track.track_xy_m[0], track.name, rgb, z_m=z)
            entities.append(
                fm.scene_entity(
                    f"plan/{track.name}",
                    t,
                    lines=[smooth, raw],
                    texts=[label],
                    metadata={
                        "vessel": track.name,
                        "role": track.role,
                        "length_m": f"{track.length_m:.3f}",
                        "turns": str(track.turns),
                    },
                )
            )
            if self._geo is not None:
                coords = lonlat(self._geo, track.track_xy_m)
                if len(coords) == 1:
                    coords = coords * 2
                features.append(
                    feature(
                        {"type": "LineString", "coordinates": coords},
                        track.name,
                        {"color": vessel_hex(i), "weight": 3, "opacity": 0.9},
                        role=track.role,
                        length_m=round(track.length_m, 3),
                    )
                )
        self._write(
            TOPIC_PLAN_SCENE, "foxglove.SceneUpdate", t, fm.scene_update(t, entities=entities)
        )
        if self._geo is not None:
            leader = plan.tracks[0].track_xy_m
            for name, xy in (("start", leader[:1]), ("goal", leader[-1:])):
                features.append(
                    feature({"type": "Point", "coordinates": lonlat(self._geo, xy)[0]}, name, {})
                )
            self._write(TOPIC_PLAN_GEOJSON, "foxglove.GeoJSON", t, fm.geojson_message(features))
        leader_track = plan.tracks[0]
        self.log(
            "info",
            f"plan: {len(plan.tracks)} vessel(s), leader {leader_track.length_m:.1f} m with "
            f"{leader_track.turns} turns",
        )

    def simulation(self, sim: SimulationResult) -> None:
        """Log every vessel's simulated motion from the current point of the clock.

        Positions are thinned to at most ``fix_rate_hz`` and ``max_fixes_per_vessel``
        per vessel (the last sample always kept); each kept sample gives a
        ``foxglove.LocationFix`` (when the chart is geo-referenced) and a
        ``chart -> VESSEL`` ``foxglove.FrameTransform``.
        Headings are the plane-frame course, counter-clockwise from east.
        Messages go out in the order of (log time, vessel, sample), a sample's
        fix before its transform; each trace's texts are formatted column-wise
        (:meth:`fm.PoseText.fixes`).

        Raises
        ------
        ValueError
            When a simulated time would put the log clock past 2**63 ns.
        """
        self._check_open()
        base = self._cursor_ns
        valid_samples = []
        for trace in sim.traces:
            t_s = np.asarray(trace.t_s, dtype=np.float64)
            xy = np.asarray(trace.xy_m, dtype=np.float64).reshape(-1, 2)
            order = np.argsort(t_s[: min(len(t_s), len(xy))], kind="stable")
            valid_samples.append(
                order[np.isfinite(xy[order]).all(axis=1) & np.isfinite(t_s[order])]
            )
        rate = self._fix_rate(
            [
                np.asarray(tr.t_s, dtype=np.float64)[v]
                for tr, v in zip(sim.traces, valid_samples, strict=True)
            ]
        )
        streams: list[_Stream] = []
        for k, (trace, valid) in enumerate(zip(sim.traces, valid_samples, strict=True)):
            t_s = np.asarray(trace.t_s, dtype=np.float64)
            keep = valid[decimate_indices(t_s[valid], rate)]
            streams += self._trace_streams(trace, k, keep, _log_times(t_s[keep], base))
        self._write_merged(streams)

    def _trace_streams(self, trace: VesselTrace, vessel: int, keep: NDArray[np.int64],
                       t_ns: NDArray[np.int64]) -> list[_Stream]:  # fmt: skip
        """The fixes (geo charts) and transforms of ``trace``'s samples ``keep`` at ``t_ns``."""
        every_xy = np.asarray(trace.xy_m, dtype=np.float64).reshape(-1, 2)
        xy = every_xy[keep]
        heading = _column(trace.heading_rad, len(every_xy))[keep]
        text = fm.PoseText.of(trace.name, vessel_rgb(vessel))
        streams = []
        if self._geo is not None and len(keep):
            latlon = self._geo.xy_m_to_latlon(xy)
            ok = np.isfinite(latlon).all(axis=1)
            speed = _column(trace.speed_mps, len(every_xy))[keep]
            fixes = text.fixes(t_ns[ok], latlon[ok, 0], latlon[ok, 1], heading[ok], speed[ok])
            streams.append(_Stream(fix_topic(trace.name), "foxglove.LocationFix", vessel,
                                   0, keep[ok], t_ns[ok], fixes))  # fmt: skip
        tfs = text.transforms(t_ns, xy[:, 0], xy[:, 1], heading)
        streams.append(_Stream(TOPIC_TF, "foxglove.FrameTransform", vessel, 1, keep, t_ns, tfs))
        cur = grid_current(self._grid)
        if cur is not None and len(keep):
            uv = currents_at(cur, xy, self._grid.cell_size_m)
            datas = [_ENCODER.encode({"timestamp": fm.stamp(int(t)), "east_mps": float(u),
                                      "north_mps": float(v), "speed_mps": math.hypot(u, v)}
                                     ).encode("utf-8")
                     for t, (u, v) in zip(t_ns.tolist(), uv.tolist(), strict=True)]  # fmt: skip
            streams.append(_Stream(current_topic(trace.name), CURRENT_SCHEMA, vessel, 2, keep,
                                   t_ns, datas))  # fmt: skip
        return streams

    def _write_merged(self, streams: list[_Stream]) -> None:
        """Write the messages of ``streams`` merged in (log time, vessel, sample, kind) order.

        Channels are registered in the order their first message goes out, as
        :meth:`_write_bytes` would; a stream starting before its topic's last log
        time is refused before anything is written.
        """
        streams = [s for s in streams if s.datas]
        if not streams:
            return
        which = np.concatenate([np.full(len(s.datas), i) for i, s in enumerate(streams)])
        t_ns = np.concatenate([s.t_ns for s in streams])
        sample = np.concatenate([s.sample for s in streams])
        vessel, kind = (np.array([getattr(s, f) for s in streams])[which]
                        for f in ("vessel", "kind"))  # fmt: skip
        order = np.lexsort((kind, sample, vessel, t_ns))
        for s in streams:
            if int(s.t_ns[0]) < self._last_ns.get(s.topic, 0):
                raise RuntimeError(f"{s.topic}: log time {int(s.t_ns[0])} ns goes backwards")
        merged = which[order]
        firsts = np.sort(np.unique(merged, return_index=True)[1]).tolist()
        channel = np.zeros(len(streams), dtype=np.int64)
        datas = [d for s in streams for d in s.datas]
        add, seq = self._writer.add_message, self._messages
        for start, end in zip(firsts, firsts[1:] + [len(order)], strict=True):
            stream = streams[int(merged[start])]  # its first message: register it here
            channel[merged[start]] = self._channel_id(stream.topic, stream.schema)
            part = order[start:end]
            for i, ch, t in zip(part.tolist(), channel[merged[start:end]].tolist(),
                                t_ns[part].tolist(), strict=True):  # fmt: skip
                add(ch, t, datas[i], t, seq)
                seq += 1
        self._messages = seq
        for s in streams:
            self._last_ns[s.topic] = max(self._last_ns.get(s.topic, 0), int(s.t_ns[-1]))
        self._cursor_ns = max(self._cursor_ns, int(t_ns[order[-1]]))

    def _fix_rate(self, times: list[NDArray[np.float64]]) -> float:
        """Sampling rate (Hz, 0 = every sample) for traces sampled at sorted ``times``."""
        rate = self._fix_rate_hz if self._fix_rate_hz > 0 else math.inf
        longest = max((float(t[-1] - t[0]) for t in times if len(t)), default=0.0)
        if self._max_fixes > 0 and longest > 0:
            rate = min(rate, max(self._max_fixes - 1, 1) / longest)
        return 0.0 if math.isinf(rate) else rate

    def attach(self, file: Path) -> None:
        """Attach ``file`` (at the log's start time), e.g. a preview rendered meanwhile.

        A file that cannot be read is reported on ``/log`` and skipped.
        """
        self._check_open()
        self._attach(Path(file))

    def log(self, level: int | str, message: str) -> None:
        """Log a message on ``/log`` at the current point of the clock.

        Parameters
        ----------
        level : int or str
            A Foxglove level 1-5 (1 DEBUG ... 5 FATAL), a Python logging level
            (``logging.INFO``, ...) or a name (debug, info, warning, error, fatal).
        message : str
            The text.
        """
        self._check_open()
        value = foxglove_level(level)
        t = max(self._cursor_ns, self._last_ns.get(TOPIC_LOG, 0))
        self._write(TOPIC_LOG, "foxglove.Log", t, fm.log_message(t, value, message))

    def close(self) -> None:
        """Finish the MCAP (summary, indexes, footer) and move it to :attr:`path`.

        Safe to call twice. Raises :class:`~usvplan.errors.OutputError` when the
        file cannot be finished (nothing is left behind then).
        """
        if self._closed:
            return
        self._closed = True
        try:
            status = {
                "status": self._status,
                "iterations": str(self._iterations),
                "messages": str(self._messages),
            }
            if self._error:
                status["error"] = self._error
            self._writer.add_metadata("usvplan.status", status)
            self._writer.finish()  # type: ignore[no-untyped-call]
        except BaseException as exc:
            self._output.__exit__(type(exc), exc, exc.__traceback__)
            raise
        self._output.__exit__(None, None, None)
        LOGGER.info("run log written to %s (%d messages)", self._path, self._messages)

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: types.TracebackType | None,
    ) -> None:
        if exc is not None and not self._closed:
            interrupted = isinstance(exc, KeyboardInterrupt)
            self._status = "interrupted" if interrupted else "failed"
            self._error = f"{type(exc).__name__}: {exc}"
            with contextlib.suppress(Exception):
                self.log("warning" if interrupted else "error", f"run stopped: {self._error}")
        self.close()

    # --- internals ----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"run log {self._path} is already closed")

    def _schema_id(self, name: str) -> int:
        """Register a schema once: official text for ``foxglove.*``, ours for the rest."""
        if name not in self._schemas:
            if name.startswith("foxglove."):
                data = fm.official_schema(name.removeprefix("foxglove."))
            elif name == CURRENT_SCHEMA:
                data = fm.dumps(_current_schema())
            else:
                data = fm.dumps(fm.aco_iteration_schema())
            self._schemas[name] = self._writer.register_schema(
                name=name, encoding=SchemaEncoding.JSONSchema, data=data
            )
        return self._schemas[name]

    def _channel_id(self, topic: str, schema: str) -> int:
        """The channel of ``topic``, registered (with its schema) on first use."""
        if topic not in self._channels:
            self._channels[topic] = self._writer.register_channel(
                topic=topic,
                message_encoding=MessageEncoding.JSON,
                schema_id=self._schema_id(schema),
            )
        return self._channels[topic]

    def _write(self, topic: str, schema: str, t_ns: int, payload: fm.Json) -> None:
        """Add one JSON message with log and publish time ``t_ns``."""
        self._write_bytes(topic, schema, t_ns, _ENCODER.encode(payload).encode("utf-8"))

    def _write_bytes(self, topic: str, schema: str, t_ns: int, data: bytes) -> None:
        """Add one message of JSON text ``data`` (as :func:`fm.dumps` writes it) at ``t_ns``."""
        if t_ns < self._last_ns.get(topic, 0):
            raise RuntimeError(f"{topic}: log time {t_ns} ns goes backwards")  # a bug here
        self._writer.add_message(
            channel_id=self._channel_id(topic, schema),
            log_time=t_ns,
            publish_time=t_ns,
            data=data,
            sequence=self._messages,
        )
        self._last_ns[topic] = t_ns
        self._messages += 1


@dataclass(frozen=True, slots=True)
class _Stream:
    """One topic's messages of one trace, in time order, before merging with the others."""

    topic: str
    schema: str
    vessel: int
    kind: int  # 0 fix, 1 transform: a sample's fix goes out first
    sample: NDArray[np.int64]
    t_ns: NDArray[np.int64]
    datas: list[bytes]


def _log_times(t_s: NDArray[np.float64], base_ns: int) -> NDArray[np.int64]:
    """Log times of simulated times ``t_s`` (s, negative as 0) from ``base_ns``, to the ns.

    Rounds half to even, as Python's ``round`` does.

    Examples
    --------
    >>> _log_times(np.array([-1.0, 0.5e-9, 1.5e-9, 2.25]), 10).tolist()
    [10, 10, 12, 2250000010]
    """
    offset = np.rint(np.maximum(t_s, 0.0) * _NS)
    if offset.size and float(offset.max()) > 2**63 - 1 - base_ns:
        raise ValueError(f"simulated time {float(t_s.max())} s is past the log clock's end")
    times: NDArray[np.int64] = offset.astype(np.int64) + np.int64(base_ns)
    return times


def _column(values: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """The first ``n`` of ``values`` as floats, nan where missing (past its end)."""
    out = np.full(n, np.nan)
    head = np.asarray(values, dtype=np.float64).ravel()[:n]
    out[: len(head)] = head
    return out


def _grid_meta(grid: Grid) -> dict[str, Any]:
    """The grid's description for the run metadata (as in the ``.grid.npz`` meta)."""
    return {
        "source_name": grid.source_name,
        "source_sha256": grid.source_sha256,
        "rows": grid.rows,
        "cols": grid.cols,
        "cell_size_m": grid.cell_size_m,
        "cell_px": grid.cell_px,
        "expansion_rate": grid.expansion_rate,
        "clearance_m": grid.clearance_m,
        "crs": grid.georef.crs if grid.georef else None,
        "transform": list(grid.georef.transform) if grid.georef else None,
        "default_start": asdict(grid.default_start) if grid.default_start else None,
        "default_goal": asdict(grid.default_goal) if grid.default_goal else None,
    }
