"""The options of one sim-boat, as a value: :class:`SimBoatConfig`, and back to CLI options.

The field names are the ``usvplan sim-boat`` option names (``max_speed_mps``
is ``--max-speed-mps``), so :func:`config_to_args` can hand a configuration to
a ``usvplan sim-boat`` process; a bad value raises
:class:`~usvplan.errors.ParameterError` naming the option.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from usvplan.errors import ParameterError
from usvplan.export.missions.upload import validate_connection
from usvplan.simboat.boat_model import BoatLimits, Water
from usvplan.simboat.pilot import PilotSettings

__all__ = ["SimBoatConfig", "chart_current", "config_to_args"]


def chart_current(path: str) -> Callable[[float, float], tuple[float, float]]:
    """The current (east, north m/s) of a geo-referenced ``.grid.npz`` at a lat/lon (degrees).

    Sampled as the planner's schedule and check simulation do
    (:mod:`usvplan.plan.safety.flow_field`), so a sim-boat sails the water the plan was
    timed for.

    Raises
    ------
    InputFileError
        The file is not a readable grid.
    ParameterError
        The grid has no geo-reference or no current.
    """
    from usvplan.chart.store import load_grid
    from usvplan.frames import GeoFrame
    from usvplan.plan.safety.flow_field import current_at, grid_current

    grid = load_grid(path)
    cur = grid_current(grid)
    if grid.georef is None or cur is None:
        raise ParameterError(f"current-grid {path}: the grid has no "
                             f"{'geo-reference' if grid.georef is None else 'current'}")
    geo = GeoFrame.for_grid(grid)
    cell = float(grid.cell_size_m)

    def at(lat_deg: float, lon_deg: float) -> tuple[float, float]:
        x, y = geo.latlon_to_xy_m(np.array([[lat_deg, lon_deg]]))[0]
        east, north = current_at(cur, float(x), float(y), cell)
        return float(east), float(north)

    return at


def _check_connect(text: str) -> None:
    """A pymavlink connection string; a listening one (udpin/tcpin) may ask for port 0."""
    scheme, _, rest = text.partition(":")
    host, _, port = rest.rpartition(":")
    if scheme in ("udpin", "tcpin") and host and port == "0":
        return
    validate_connection(text)


@dataclass(frozen=True, slots=True)
class SimBoatConfig:
    """Everything a sim-boat is told (the ``usvplan sim-boat`` options, by the same names).

    Speeds m/s, angles degrees compass (the current flows TOWARD ``current_deg``),
    times seconds of the simulated clock unless said otherwise. ``signing_key`` is a
    key file (:func:`usvplan.export.missions.signing.read_signing_key`): the boat
    signs and rejects unsigned packets, as ArduPilot with a key does.
    ``refuse_message_interval``: MAV_CMD_SET_MESSAGE_INTERVAL is answered
    MAV_RESULT_UNSUPPORTED (an autopilot that takes only REQUEST_DATA_STREAM);
    ``reboot_after_s``: the boat reboots once, this many simulated seconds after it
    was first armed (its clock starts again, disarmed in HOLD, mission kept).
    """

    connect: str = "udpin:127.0.0.1:0"
    name: str = "sim-boat"
    sysid: int = 1
    start: tuple[float, float] | None = None
    heading_deg: float | None = None
    max_speed_mps: float = 1.2
    turn_rate_rad_s: float = 1.5
    accel_mps2: float = 1.0
    current_mps: float = 0.0
    current_deg: float = 0.0
    current_grid: str | None = None
    speed_bias: float = 1.0
    time_scale: float = 1.0
    step_s: float = 0.05
    fix_delay_s: float = 1.0
    stream_hz: float = 5.0
    cruise_speed_mps: float | None = None
    wp_radius_m: float = 2.0
    loiter_radius_m: float = 2.0
    mission_done_loiter: bool = False
    max_wall_step_s: float = 0.25
    signing_key: Path | None = None
    refuse_message_interval: bool = False
    reboot_after_s: float | None = None

    def __post_init__(self) -> None:
        _check_connect(self.connect)
        if not 1 <= self.sysid <= 254:
            raise ParameterError(f"system id must be 1-254, got {self.sysid}")
        positive = ("max_speed_mps", "turn_rate_rad_s", "accel_mps2", "speed_bias", "time_scale",
                    "step_s", "stream_hz", "wp_radius_m", "loiter_radius_m", "max_wall_step_s")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name.replace('_', '-')} must be > 0, got {value}")
        for name in ("current_mps", "fix_delay_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"{name.replace('_', '-')} must be >= 0, got {value}")
        if not math.isfinite(self.current_deg):
            raise ParameterError(f"current-deg must be a number, got {self.current_deg}")
        if self.cruise_speed_mps is not None and not (
                math.isfinite(self.cruise_speed_mps) and self.cruise_speed_mps > 0):
            raise ParameterError(f"cruise-speed-mps must be > 0, got {self.cruise_speed_mps}")
        if self.start is not None:
            lat, lon = self.start
            if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 89
                    and abs(lon) <= 180):
                raise ParameterError(f"start {lat},{lon} is not a position (|lat| <= 89, "
                                     "|lon| <= 180)")
        if self.reboot_after_s is not None and not (
                math.isfinite(self.reboot_after_s) and self.reboot_after_s >= 0):
            raise ParameterError(f"reboot-after-s must be >= 0, got {self.reboot_after_s}")
        if self.step_s > 1.0:
            raise ParameterError(f"step-s must be at most 1 s, got {self.step_s}")

    def limits(self) -> BoatLimits:
        """The hull's limits."""
        return BoatLimits(self.max_speed_mps, self.turn_rate_rad_s, self.accel_mps2)

    def water(self) -> Water:
        """The current and the speed bias."""
        return Water.from_current(self.current_mps, self.current_deg, self.speed_bias)

    def settings(self) -> PilotSettings:
        """The autopilot's parameters."""
        cruise = self.max_speed_mps if self.cruise_speed_mps is None else self.cruise_speed_mps
        return PilotSettings(cruise_speed_mps=cruise, wp_radius_m=self.wp_radius_m,
                             loiter_radius_m=self.loiter_radius_m,
                             lookahead_m=self.limits().default_lookahead_m(),
                             mission_done_loiter=self.mission_done_loiter)


def config_to_args(config: SimBoatConfig) -> list[str]:
    """The ``usvplan sim-boat`` options that give ``config`` (``--connect`` and non-defaults)."""
    default = SimBoatConfig()
    args: list[str] = []
    for f in fields(SimBoatConfig):
        value = getattr(config, f.name)
        if value == getattr(default, f.name) and f.name != "connect":
            continue
        option = "--" + f.name.replace("_", "-")
        if isinstance(value, bool):
            args.append(option)
        elif f.name == "start":
            args += [option, f"{value[0]!r},{value[1]!r}"]
        else:
            args += [option, repr(value) if isinstance(value, float) else str(value)]
    return args
