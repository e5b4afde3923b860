"""``usvplan upload RUN --connect VESSEL=CONNECTION ...``: send missions over MAVLink.

Each vessel gets its mission, fence and rally points over its own link (the
MAVLink mission protocol, pymavlink). One line per vessel on stdout; exit 0
when every upload was accepted (and read back identical), 1 when any failed,
2 for a bad run folder, vessel name, connection string or signing key file.
``--signing-key FILE`` signs the links (MAVLink 2 signing); ``--setup-signing``
installs that key on every vessel first (SETUP_SIGNING, over a cable).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from usvplan.cli.options import connect_arg, connections_of, non_negative_int, positive_float


def add_signing_arg(p: argparse.ArgumentParser) -> None:
    """``--signing-key FILE`` (upload, run)."""
    p.add_argument("--signing-key", type=Path, metavar="FILE",
                   help="sign every MAVLink packet with the 32-byte secret in FILE (32 raw "
                   "bytes, or 64 hex digits), and ignore a vessel's unsigned packets once it "
                   "signs (MAVLink 2 signing, as ArduPilot)")


def signing_key_of(args: argparse.Namespace) -> bytes | None:
    """The key of ``--signing-key`` (None without it); a bad file raises InputFileError."""
    from usvplan.export.missions.signing import read_signing_key

    return None if args.signing_key is None else read_signing_key(args.signing_key)


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan upload``."""
    p = sub.add_parser(
        "upload",
        help="upload each vessel's mission and fence over MAVLink",
        description="Send each named vessel its mission (VESSEL.waypoints), geofence and rally "
        "points (VESSEL.plan) with the MAVLink mission protocol, one link per vessel, then read "
        "the mission back to verify it.",
    )
    p.add_argument("run_dir", metavar="RUN", type=Path, help="a missions/RUN folder")
    p.add_argument(
        "--connect",
        metavar="VESSEL=CONNECTION",
        type=connect_arg,
        action="append",
        required=True,
        help="vessel name and pymavlink connection, e.g. leader=udpout:192.168.1.10:14550 "
        "(repeat per vessel)",
    )
    p.add_argument("--timeout", type=positive_float, default=1.5, metavar="S",
                   help="seconds to wait for each answer before re-sending (default 1.5)")
    p.add_argument("--retries", type=non_negative_int, default=3, metavar="N",
                   help="re-sends in a row before a transfer fails (default 3)")
    p.add_argument("--heartbeat-timeout", type=positive_float, default=5.0, metavar="S",
                   help="seconds to wait for a vehicle's first heartbeat (default 5)")
    p.add_argument("--no-verify", action="store_true",
                   help="do not read the mission back after the upload")
    add_signing_arg(p)
    p.add_argument("--setup-signing", action="store_true",
                   help="first install the --signing-key on every vessel (SETUP_SIGNING; send "
                   "it over a cable: it crosses the link in clear), then upload signed")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Upload and print one line per vessel."""
    from usvplan.export.missions.upload import upload_missions

    key = signing_key_of(args)
    reports = upload_missions(
        args.run_dir,
        connections_of(args.connect),
        timeout_s=args.timeout,
        retries=args.retries,
        heartbeat_timeout_s=args.heartbeat_timeout,
        verify=not args.no_verify,
        signing_key=key,
        setup_signing=args.setup_signing,
    )
    for report in reports:
        print(report.line())
    failed = [r.vessel for r in reports if not r.ok]
    if failed:
        print(f"usvplan upload: {len(failed)} of {len(reports)} vessels failed: "
              f"{', '.join(failed)}", file=sys.stderr)
        return 1
    return 0
