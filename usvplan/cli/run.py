"""``usvplan run RUN --connect VESSEL=CONNECTION ...``: sail the plan with the fleet.

Checks everything it can before the first packet (run folder, vessel names,
every vessel of the run connected, connection strings; then every vessel's
heartbeat), verifies each vessel holds its mission (``--upload`` sends it
first), starts the fleet together, keeps it on the plan's clock, holds it on a
broken safety rule, and logs the voyage to ``RUN/voyage-YYYYmmdd-HHMMSS.mcap``.
Exit 0 when every vessel completed its mission; 1 when the voyage ended at a
hold (``--resume end``, nobody to answer it, ``--command end``) or a safety
check stopped it before the start (a vessel without its mission, its fix, or a
position stream of at least 2 Hz); 2 for bad input (nothing sent); 130 after
Ctrl-C or SIGTERM (every vessel put in LOITER first).

``usvplan run RUN --command resume|end|status`` talks to the voyage of RUN
running elsewhere (its socket ``RUN/.voyage.sock``) and prints its answer:
exit 0 when done, 1 when refused (not held, still starting), 2 when no voyage
of RUN is running (nothing sent to any vessel).
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

from usvplan.cli.options import connect_arg, connections_of, non_negative_int, positive_float
from usvplan.cli.upload import add_signing_arg, signing_key_of


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan run``."""
    p = sub.add_parser(
        "run",
        help="start the fleet on its missions and keep it on the plan's clock",
        description="Start every vessel of a run together (AUTO), keep each on its planned "
        "schedule with speed commands, hold the whole fleet when a safety rule breaks, and log "
        "the voyage to RUN/voyage-YYYYmmdd-HHMMSS.mcap.",
    )
    p.add_argument("run_dir", metavar="RUN", type=Path, help="a missions/RUN folder")
    p.add_argument("--connect", metavar="VESSEL=CONNECTION", type=connect_arg, action="append",
                   default=None, help="vessel name and pymavlink connection, e.g. "
                   "leader=udpout:192.168.1.10:14550 (one per vessel of the run)")
    p.add_argument("--upload", action="store_true",
                   help="upload every vessel's mission, fence and rally points first")
    add_signing_arg(p)  # --signing-key FILE: MAVLink 2 signing of every link
    p.add_argument("--live", metavar="[HOST:]PORT",
                   help="serve the voyage live over the Foxglove WebSocket protocol (the voyage "
                   "log's topics: Map and Plot panels), e.g. 8765 (host default 127.0.0.1; a "
                   "port in use: exit 2, nothing sent)")
    p.add_argument("--tolerance-s", type=positive_float, default=2.0, metavar="S",
                   help="lag tolerated before a speed correction, seconds (default 2)")
    p.add_argument("--tolerance-m", type=positive_float, default=2.0, metavar="M",
                   help="along-track distance from the planned position tolerated, metres "
                   "(default 2: two vessels each that far off close by twice it, so keep it "
                   "well under the plan's separation room)")
    p.add_argument("--horizon-s", type=positive_float, default=10.0, metavar="S",
                   help="plan seconds within which a correction regains the clock; a vessel "
                   "that cannot regain it so soon at top speed holds the others back to it "
                   "(default 10)")
    p.add_argument("--link-timeout", type=positive_float, default=5.0, metavar="S",
                   help="hold the fleet after this many seconds without a vessel's heartbeat "
                   "(default 5)")
    p.add_argument("--heartbeat-timeout", type=positive_float, default=10.0, metavar="S",
                   help="a vessel silent this long before the start is unreachable (default 10)")
    p.add_argument("--fix-timeout", type=positive_float, default=30.0, metavar="S",
                   help="seconds to wait for every vessel's 3D GPS fix (default 30)")
    p.add_argument("--off-track-m", type=positive_float, default=None, metavar="M",
                   help="off-track limit, metres (default: max(grid clearance, the plan's "
                   "min clearance to land))")
    p.add_argument("--resume", default="operator", metavar="POLICY",
                   help="after a hold: operator (type 'resume' or 'end', default; with stdin "
                   "closed a hold ends the voyage), command (wait for --command from "
                   "elsewhere), end (end the voyage, fleet in LOITER, exit 1) or auto-after:S "
                   "(resume S s after the hold once no rule is broken)")
    p.add_argument("--rate", type=positive_float, default=5.0, metavar="HZ",
                   help="telemetry rate asked of every vessel, Hz (default 5; with "
                   "SET_MESSAGE_INTERVAL, or REQUEST_DATA_STREAM where that is refused). The "
                   "rates each vessel really sends are measured and reported; a position "
                   "slower than 2 Hz stops the start (exit 1, nothing armed)")
    p.add_argument("--timeout", type=positive_float, default=1.5, metavar="S",
                   help="mission protocol answer timeout, seconds (default 1.5)")
    p.add_argument("--retries", type=non_negative_int, default=3, metavar="N",
                   help="mission protocol re-sends (default 3)")
    p.add_argument("--command", choices=("resume", "end", "status"), default=None,
                   dest="voyage_command",  # args.command is the subcommand's name
                   help="do not sail: tell the voyage of RUN running elsewhere to resume from "
                   "its hold or to end (fleet in LOITER), or ask its status")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """:func:`_run`, with SIGTERM (a service stopped) taken as Ctrl-C: the fleet in LOITER."""
    with _sigterm_as_ctrl_c():
        return _run(args)


@contextlib.contextmanager
def _sigterm_as_ctrl_c() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt while inside (main thread only; restored after)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run(args: argparse.Namespace) -> int:
    """Validate, sail, print the outcome (or send ``--command`` to a running voyage)."""
    if args.voyage_command is not None:
        return _command(args)
    if not args.connect:
        from usvplan.errors import ParameterError

        raise ParameterError("--connect VESSEL=CONNECTION is required (one per vessel of the "
                             "run), or --command to talk to a running voyage")
    from usvplan.export.missions.upload import validate_connection
    from usvplan.sail.control import SpeedLaw
    from usvplan.sail.live_view import LiveView, parse_live_address
    from usvplan.sail.run_folder import load_voyage_plan
    from usvplan.sail.supervisor import ResumePolicy, RunOptions, run_voyage

    key = signing_key_of(args)
    live_at = None if args.live is None else parse_live_address(args.live)
    connections = {name: validate_connection(c)
                   for name, c in connections_of(args.connect).items()}
    options = RunOptions(
        law=SpeedLaw(tolerance_s=args.tolerance_s, tolerance_m=args.tolerance_m,
                     horizon_s=args.horizon_s),
        link_timeout_s=args.link_timeout, heartbeat_timeout_s=args.heartbeat_timeout,
        fix_timeout_s=args.fix_timeout, upload=args.upload,
        resume=ResumePolicy.parse(args.resume), off_track_m=args.off_track_m,
        message_rate_hz=args.rate, mission_timeout_s=args.timeout,
        mission_retries=args.retries, signing_key=key,
    )
    plan = load_voyage_plan(args.run_dir, list(connections))
    live = None if live_at is None else LiveView(*live_at)  # a port in use: exit 2
    if live is not None:
        print(f"live view: {live.url} (Foxglove: Open connection, Foxglove WebSocket)",
              flush=True)
    try:
        outcome = run_voyage(plan, connections, replace(options, tap=live), out=sys.stdout,
                             stdin=sys.stdin if options.resume.kind == "operator" else None)
    finally:
        if live is not None:
            live.close()
    spread = ("-" if outcome.arrival_spread_s is None
              else f"{outcome.arrival_spread_s:.1f} s")
    print(f"voyage {outcome.status}: formation error mean {outcome.formation_error_mean_m:.1f} m"
          f" / max {outcome.formation_error_max_m:.1f} m (the missions on the clock: max "
          f"{outcome.scheduled_formation_error_max_m:.1f} m), arrival spread {spread}, "
          f"{outcome.speed_commands} speed commands")
    print(f"wrote {outcome.log_path}")
    if outcome.status != "complete":
        for hold in outcome.holds:
            print(f"usvplan run: {hold.line()}", file=sys.stderr)
        if outcome.end_detail:
            print(f"usvplan run: {outcome.end_detail}", file=sys.stderr)
        return 1
    return 0


def _command(args: argparse.Namespace) -> int:
    """``--command``: send it, print the answer; 0 done, 1 refused."""
    from usvplan.sail.command_socket import send_command

    reply = send_command(args.run_dir, args.voyage_command)
    ok = reply.startswith("ok")
    print(f"usvplan run: {reply}", file=sys.stdout if ok else sys.stderr)
    return 0 if ok else 1
