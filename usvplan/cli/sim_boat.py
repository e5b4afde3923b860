"""``usvplan sim-boat --connect udpin:HOST:PORT [...]``: a simulated ArduPilot Rover boat.

Prints one line once its link is open (the connection a ground station uses,
e.g. ``udpout:127.0.0.1:14551`` for ``usvplan upload``/``run``), then runs
until Ctrl-C (or SIGTERM), which ends it cleanly with exit 0. ``-v`` logs its
mode changes. ``--signing-key FILE`` makes it sign and reject unsigned packets,
as ArduPilot with a key does; it says at the end how many it ignored.
``--refuse-message-interval`` and ``--reboot-after-s S`` (or SIGUSR1) play an
autopilot that takes only REQUEST_DATA_STREAM and one that reboots. Bad
options (and a bad key file): one line, exit 2.
"""

from __future__ import annotations

import argparse
import signal
import threading
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

from usvplan.cli.options import (
    finite_float,
    latlon_arg,
    non_negative_float,
    positive_float,
    positive_int,
)
from usvplan.errors import ParameterError

if TYPE_CHECKING:
    from usvplan.simboat.launch import SimBoatConfig


def _sysid(text: str) -> int:
    value = positive_int(text)
    if value > 254:
        raise argparse.ArgumentTypeError(f"a MAVLink system id is 1-254, got {text!r}")
    return value


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan sim-boat``."""
    p = sub.add_parser(
        "sim-boat",
        help="a simulated ArduPilot Rover boat over MAVLink (for upload/run without boats)",
        description="Run a simulated boat that speaks MAVLink as ArduPilot Rover does: "
        "mission protocol, arming, HOLD/LOITER/AUTO, DO_CHANGE_SPEED, position streams. It "
        "flies the unicycle of `usvplan simulate` with a current and a speed bias, and says "
        "it is a SIMULATOR in its status texts.",
    )
    p.add_argument("--connect", required=True, metavar="CONNECTION",
                   help="pymavlink connection: udpin:127.0.0.1:PORT (PORT 0: a free one), "
                   "tcpin:HOST:PORT, or udpout:HOST:PORT toward a listening ground station")
    p.add_argument("--name", default="sim-boat", help="name in logs and status texts")
    p.add_argument("--sysid", type=_sysid, default=1, metavar="N",
                   help="MAVLink system id (default 1)")
    p.add_argument("--start", type=latlon_arg, metavar="LAT,LON",
                   help="start position (default: the home of the first mission uploaded)")
    p.add_argument("--heading-deg", type=finite_float, metavar="DEG",
                   help="start heading, compass (default: along the mission's first leg)")
    p.add_argument("--signing-key", type=Path, metavar="FILE",
                   help="MAVLink 2 signing with the 32-byte secret in FILE (32 raw bytes, or 64 "
                   "hex digits): sign every packet, reject unsigned ones but RADIO_STATUS, as "
                   "ArduPilot does (default: no key until a SETUP_SIGNING installs one)")
    hull = p.add_argument_group("hull (usvplan simulate's unicycle)")
    hull.add_argument("--max-speed-mps", type=positive_float, default=1.2, metavar="V",
                      help="top speed through the water (default 1.2)")
    hull.add_argument("--turn-rate-rad-s", type=positive_float, default=1.5, metavar="R",
                      help="largest turn rate (default 1.5)")
    hull.add_argument("--accel-mps2", type=positive_float, default=1.0, metavar="A",
                      help="largest speed change per second (default 1)")
    water = p.add_argument_group("disturbance")
    water.add_argument("--current-mps", type=non_negative_float, default=0.0, metavar="V",
                       help="uniform current speed (default 0)")
    water.add_argument("--current-deg", type=finite_float, default=0.0, metavar="DEG",
                       help="direction the current flows TOWARD, compass (default 0)")
    water.add_argument("--current-grid", metavar="GRID",
                       help="a geo-referenced .grid.npz whose current (usvplan ingest/plan "
                       "--current) flows where the boat is, added to --current-mps")
    water.add_argument("--speed-bias", type=positive_float, default=1.0, metavar="K",
                       help="achieved / commanded speed, e.g. 0.9 for a boat 10%% slow")
    sim = p.add_argument_group("simulation")
    sim.add_argument("--time-scale", type=positive_float, default=1.0, metavar="K",
                     help="simulated seconds per wall second (default 1)")
    sim.add_argument("--step-s", type=positive_float, default=0.05, metavar="S",
                     help="integration step, simulated seconds (default 0.05)")
    sim.add_argument("--max-wall-step-s", type=positive_float, default=0.25, metavar="S",
                     help="most wall time one loop turn may simulate (default 0.25)")
    sim.add_argument("--fix-delay-s", type=non_negative_float, default=1.0, metavar="S",
                     help="simulated seconds from a position to a 3D GPS fix (default 1)")
    sim.add_argument("--stream-hz", type=positive_float, default=5.0, metavar="HZ",
                     help="position stream rate, wall clock (default 5)")
    pilot = p.add_argument_group("autopilot (ArduPilot Rover parameters)")
    pilot.add_argument("--cruise-speed-mps", type=positive_float, metavar="V",
                       help="default mission speed WP_SPEED (default the top speed)")
    pilot.add_argument("--wp-radius-m", type=positive_float, default=2.0, metavar="M",
                       help="waypoint radius WP_RADIUS (default 2)")
    pilot.add_argument("--loiter-radius-m", type=positive_float, default=2.0, metavar="M",
                       help="loiter radius LOIT_RADIUS (default 2)")
    pilot.add_argument("--mission-done-loiter", action="store_true",
                       help="loiter after the last item (MIS_DONE_BEHAVE 1) instead of "
                       "stopping and drifting (0, the default)")
    faults = p.add_argument_group("faults (to test a ground station)")
    faults.add_argument("--refuse-message-interval", action="store_true",
                        help="answer MAV_CMD_SET_MESSAGE_INTERVAL with UNSUPPORTED and stream "
                        "at --stream-hz unless asked with REQUEST_DATA_STREAM (an older or "
                        "other autopilot)")
    faults.add_argument("--reboot-after-s", type=non_negative_float, default=None, metavar="S",
                        help="reboot once, S simulated seconds after first armed: silent for "
                        "a second, then its clock (time_boot_ms) starts again, disarmed in "
                        "HOLD, the mission kept. SIGUSR1 reboots it at any time")
    p.set_defaults(run=run)


def _config(args: argparse.Namespace) -> SimBoatConfig:
    from usvplan.simboat.launch import SimBoatConfig

    return SimBoatConfig(
        connect=args.connect, name=args.name, sysid=args.sysid,
        start=None if args.start is None else (args.start.lat_deg, args.start.lon_deg),
        heading_deg=args.heading_deg, max_speed_mps=args.max_speed_mps,
        turn_rate_rad_s=args.turn_rate_rad_s, accel_mps2=args.accel_mps2,
        current_mps=args.current_mps, current_deg=args.current_deg,
        current_grid=args.current_grid,
        speed_bias=args.speed_bias, time_scale=args.time_scale, step_s=args.step_s,
        fix_delay_s=args.fix_delay_s, stream_hz=args.stream_hz,
        cruise_speed_mps=args.cruise_speed_mps, wp_radius_m=args.wp_radius_m,
        loiter_radius_m=args.loiter_radius_m, mission_done_loiter=args.mission_done_loiter,
        max_wall_step_s=args.max_wall_step_s, signing_key=args.signing_key,
        refuse_message_interval=args.refuse_message_interval,
        reboot_after_s=args.reboot_after_s,
    )


def run(args: argparse.Namespace) -> int:
    """Run the boat until Ctrl-C or SIGTERM."""
    from usvplan.simboat.launch import SimBoat

    config = _config(args)
    boat = SimBoat(config)
    stop = threading.Event()

    def serve() -> None:
        try:
            boat.serve(stop)
        except OSError:
            pass  # wait_ready reports it

    def on_term(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous = signal.signal(signal.SIGTERM, on_term)
    previous_usr1 = signal.signal(signal.SIGUSR1, lambda signum, frame: boat.reboot())
    thread = threading.Thread(target=serve, name="sim-boat", daemon=True)
    thread.start()
    try:
        try:
            gcs = boat.wait_ready()
        except OSError as exc:
            raise ParameterError(f"--connect {config.connect}: {exc}") from None
        signed = ", signed" if boat.signing.enabled else ""
        print(f"usvplan sim-boat {config.name}: SIMULATOR, system {config.sysid}, on "
              f"{config.connect}, time x{config.time_scale:g}{signed}; ground station: {gcs}",
              flush=True)
        while thread.is_alive():
            thread.join(timeout=0.2)
    except KeyboardInterrupt:
        pass
    finally:
        stop.set()
        thread.join(timeout=5.0)
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGUSR1, previous_usr1)
    print(f"usvplan sim-boat {config.name}: stopped at t = {boat.t_s:.1f} s (simulated)",
          flush=True)
    if boat.signing.enabled:
        print(f"usvplan sim-boat {boat.signing.line(config.name)}", flush=True)
    return 0
