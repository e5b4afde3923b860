"""``usvplan upload``: send each vessel its mission, fence and rally points over MAVLink.

The MAVLink mission protocol (MISSION_FORMATS.md section 4), with pymavlink:
the ground station sends MISSION_COUNT(count, mission_type); the vehicle asks
for every item with MISSION_REQUEST_INT (older firmware: MISSION_REQUEST); the
station answers each with MISSION_ITEM_INT (lat/lon as int32 degE7); the vehicle
ends with MISSION_ACK, ``MAV_MISSION_ACCEPTED`` or an error code. When the
vehicle is silent for ``timeout_s`` the station re-sends what it sent last, at
most ``retries`` times in a row. The mission (type 0, home at seq 0) comes from
``VESSEL.waypoints``; the fence (type 1, one MAV_CMD_NAV_FENCE_POLYGON_VERTEX_*
item per vertex, param1 = the polygon's vertex count) and rally points (type 2,
MAV_CMD_NAV_RALLY_POINT) from ``VESSEL.plan``. A run without a geofence uploads
an empty fence (MISSION_COUNT 0), so no fence of an earlier mission stays on the
boat; several inclusion polygons are uploaded as they are, and the report says
the boat needs ``FENCE_OPTIONS`` bit 1 (union of inclusion areas). After the
upload the mission is read back (MISSION_REQUEST_LIST), and so are the fence and
rally points, and compared, because a failed upload can leave an old mission in
place.

MAVLink 2 is needed for ``mission_type``: each link gets its own MAVLink 2
encoder instead of switching pymavlink's process-wide dialect (the
``MAVLINK20`` environment variable).

With a signing key (``--signing-key``) every packet sent is signed and a
vessel's unsigned packets are ignored once it signs (:mod:`.signing`);
``setup_signing`` first installs the key on the vessel with SETUP_SIGNING and
waits until its packets come signed with it.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from usvplan.errors import InputFileError, ParameterError
from usvplan.export.missions.items import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    MAV_CMD_NAV_RALLY_POINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MissionItem,
)
from usvplan.export.missions.qgc_plan import read_plan
from usvplan.export.missions.signing import LinkSigning, signing_hint, signing_timestamp
from usvplan.export.missions.waypoints import read_waypoints
from usvplan.export.missions.write import PLAN_SUFFIX, WAYPOINTS_SUFFIX, vessel_stems
from usvplan.export.summary import read_summary
from usvplan.fileio import existing_run_folder

LOG = logging.getLogger(__name__)

__all__ = [
    "GCS_COMPONENT",
    "GCS_SYSTEM",
    "MISSION_TYPE_FENCE",
    "MISSION_TYPE_MISSION",
    "MISSION_TYPE_RALLY",
    "UploadReport",
    "VesselFiles",
    "fence_items",
    "load_vessel_files",
    "open_link",
    "rally_items",
    "to_degE7",
    "transfer_on_link",
    "upload_missions",
    "validate_connection",
    "wait_vehicle_heartbeat",
]

MISSION_TYPE_MISSION = 0
MISSION_TYPE_FENCE = 1
MISSION_TYPE_RALLY = 2
GCS_SYSTEM = 255
GCS_COMPONENT = 190  # MAV_COMP_ID_MISSIONPLANNER
MAV_MISSION_ACCEPTED = 0
MAV_TYPE_GCS = 6
_KIND = {MISSION_TYPE_MISSION: "mission", MISSION_TYPE_FENCE: "fence", MISSION_TYPE_RALLY: "rally"}
_CONNECTION_PREFIXES = ("udpout:", "udpin:", "udp:", "udpbcast:", "tcp:", "tcpin:", "/dev/",
                        "COM")


@dataclass(frozen=True, slots=True)
class UploadReport:
    """What happened to one vessel's upload.

    Attributes
    ----------
    vessel, connection : str
        Vessel name and the pymavlink connection string used.
    ok : bool
        Whether mission, fence and rally points were all accepted (and the
        mission read back identical).
    mission_items, fence_items, rally_items : int
        Items sent of each kind (mission includes home at seq 0).
    retries : int
        Re-sends after timeouts, over the whole upload.
    detail : str
        "accepted ..." or the reason of the failure.
    target_system : int or None
        The vehicle's MAVLink system id, once a heartbeat was seen.
    """

    vessel: str
    connection: str
    ok: bool
    mission_items: int
    fence_items: int
    rally_items: int
    retries: int
    detail: str
    target_system: int | None = None
    duration_s: float = field(default=0.0, compare=False)

    def line(self) -> str:
        """One line for the terminal."""
        status = "OK" if self.ok else "FAILED"
        sysid = "" if self.target_system is None else f" (system {self.target_system})"
        return (f"{self.vessel}: {status} via {self.connection}{sysid}: {self.detail} "
                f"[{self.mission_items} mission, {self.fence_items} fence, {self.rally_items} "
                f"rally items; {self.retries} retries; {self.duration_s:.1f} s]")


class _TransferFailed(Exception):
    """A mission transfer failed; the message says why."""


def to_degE7(deg: float) -> int:
    """Degrees as the int32 degE7 of MISSION_ITEM_INT (rounded to nearest)."""
    value = round(float(deg) * 1e7)
    if not -(2**31) <= value < 2**31:
        raise ValueError(f"{deg} degrees does not fit in degE7")
    return int(value)


def validate_connection(text: str) -> str:
    """Check a pymavlink connection string looks like one (``udpout:HOST:PORT`` ...).

    Raises
    ------
    ParameterError
        When it does not start with a known scheme or device path.
    """
    if not text or not text.startswith(_CONNECTION_PREFIXES):
        raise ParameterError(
            f"connection {text!r} is not a MAVLink connection; use udpout:HOST:PORT, "
            "udpin:HOST:PORT, tcp:HOST:PORT or a serial device such as /dev/ttyUSB0,57600"
        )
    if text.startswith(("udp", "tcp")):
        parts = text.split(":")
        if len(parts) != 3 or not parts[2].isdigit() or not 0 < int(parts[2]) < 65536:
            raise ParameterError(f"connection {text!r} needs HOST:PORT after the scheme")
    return text


def open_link(connection: str, *, source_system: int = GCS_SYSTEM,
              source_component: int = GCS_COMPONENT) -> Any:
    """A pymavlink connection that speaks MAVLink 2 (needed for ``mission_type``).

    Only this link's encoder is MAVLink 2; pymavlink's global dialect is left as it is.
    """
    link = mavutil.mavlink_connection(connection, source_system=source_system,
                                      source_component=source_component, autoreconnect=False)
    link.mav = mavlink2.MAVLink(link, srcSystem=source_system, srcComponent=source_component)
    link.mav.robust_parsing = True
    link.WIRE_PROTOCOL_VERSION = "2.0"
    link.first_byte = False
    return link


def fence_items(plan_doc: Mapping[str, Any]) -> list[MissionItem]:
    """The fence of a ``.plan`` document as MAVLink fence items (mission_type 1)."""
    items: list[MissionItem] = []
    for polygon in plan_doc["geoFence"]["polygons"]:
        command = (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if polygon["inclusion"]
                   else MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
        vertices = polygon["polygon"]
        if len(vertices) > 255:
            raise ValueError(f"fence polygon of {len(vertices)} vertices; ArduPilot takes 255")
        for lat, lon in vertices:
            items.append(MissionItem(len(items), 0, MAV_FRAME_GLOBAL, command,
                                     (float(len(vertices)), 0.0, 0.0, 0.0), float(lat),
                                     float(lon), 0.0))
    return items


def rally_items(plan_doc: Mapping[str, Any]) -> list[MissionItem]:
    """The rally points of a ``.plan`` document as MAVLink items (mission_type 2)."""
    return [
        MissionItem(k, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_RALLY_POINT,
                    (0.0, 0.0, 0.0, 0.0), float(p[0]), float(p[1]), float(p[2]))
        for k, p in enumerate(plan_doc["rallyPoints"]["points"])
    ]


# --- protocol ----------------------------------------------------------------------------------


@dataclass(slots=True)
class _Session:
    """One vessel's link and its counters (mutable while the upload runs)."""

    link: Any
    target_system: int
    target_component: int
    timeout_s: float
    retries: int
    retries_used: int = 0

    def wait(self, types: Sequence[str], mission_type: int) -> Any:
        """The next message of ``types`` from the target for ``mission_type``, or None."""
        deadline = time.monotonic() + self.timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            msg = self.link.recv_match(type=list(types), blocking=True, timeout=left)
            if msg is None:
                return None
            if msg.get_srcSystem() != self.target_system:
                continue
            if getattr(msg, "target_system", GCS_SYSTEM) not in (GCS_SYSTEM, 0):
                continue
            if getattr(msg, "mission_type", MISSION_TYPE_MISSION) != mission_type:
                continue
            return msg

    def send_item(self, item: MissionItem, mission_type: int) -> None:
        self.link.mav.mission_item_int_send(
            self.target_system, self.target_component, item.seq, item.frame, item.command,
            item.current, item.autocontinue, *item.params, to_degE7(item.lat_deg),
            to_degE7(item.lon_deg), item.alt_m, mission_type)

    def upload(self, items: Sequence[MissionItem], mission_type: int) -> None:
        """Run one upload transfer; raise _TransferFailed with the reason."""
        kind = _KIND[mission_type]
        mav = self.link.mav

        def send_count() -> None:
            mav.mission_count_send(self.target_system, self.target_component, len(items),
                                   mission_type)

        send_count()
        last: MissionItem | None = None
        sent: set[int] = set()
        silent = 0
        give_up = time.monotonic() + self.timeout_s * (self.retries + 1) * (len(items) + 2)
        while True:
            if time.monotonic() > give_up:
                raise _TransferFailed(f"{kind} upload did not finish in time")
            msg = self.wait(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                            mission_type)
            if msg is None:
                if silent >= self.retries:
                    step = "the item count" if last is None else f"item {last.seq}"
                    raise _TransferFailed(
                        f"no answer to {kind} {step} after {self.retries + 1} tries of "
                        f"{self.timeout_s:g} s (vehicle off, wrong port, or link down)")
                silent += 1
                self.retries_used += 1
                if last is None:
                    send_count()
                else:
                    self.send_item(last, mission_type)
                continue
            silent = 0
            if msg.get_type() == "MISSION_ACK":
                if msg.type != MAV_MISSION_ACCEPTED:
                    raise _TransferFailed(f"vehicle rejected the {kind}: {_result_name(msg.type)}")
                if len(sent) == len(items):
                    return
                if not sent and not items:
                    return
                continue  # a stale ACK of an earlier transfer
            seq = int(msg.seq)
            if not 0 <= seq < len(items):
                raise _TransferFailed(f"vehicle asked for {kind} item {seq} of {len(items)}")
            last = items[seq]
            self.send_item(last, mission_type)
            sent.add(seq)

    def download(self, mission_type: int) -> list[Any]:
        """Read back the vehicle's items of ``mission_type`` (MISSION_ITEM_INT messages)."""
        kind = _KIND[mission_type]
        mav = self.link.mav
        count_msg = None
        for _ in range(self.retries + 1):
            mav.mission_request_list_send(self.target_system, self.target_component,
                                          mission_type)
            count_msg = self.wait(["MISSION_COUNT"], mission_type)
            if count_msg is not None:
                break
            self.retries_used += 1
        if count_msg is None:
            raise _TransferFailed(f"no answer to the {kind} read-back request")
        got: list[Any] = []
        for seq in range(int(count_msg.count)):
            item = None
            for _ in range(self.retries + 1):
                mav.mission_request_int_send(self.target_system, self.target_component, seq,
                                             mission_type)
                item = self.wait(["MISSION_ITEM_INT"], mission_type)
                while item is not None and int(item.seq) != seq:
                    item = self.wait(["MISSION_ITEM_INT"], mission_type)
                if item is not None:
                    break
                self.retries_used += 1
            if item is None:
                raise _TransferFailed(f"no answer when reading back {kind} item {seq}")
            got.append(item)
        mav.mission_ack_send(self.target_system, self.target_component, MAV_MISSION_ACCEPTED,
                             mission_type)
        return got


def _result_name(code: int) -> str:
    entry = mavlink2.enums.get("MAV_MISSION_RESULT", {}).get(int(code))
    return f"{entry.name} ({code})" if entry is not None else f"result {code}"


def _compare_read_back(items: Sequence[MissionItem], got: Sequence[Any], mission_type: int
                       ) -> str | None:
    """Why the read-back items differ from the ones sent, or None.

    A mission's seq 0 is the vehicle's own home; of the other items the command
    and the degE7 position must match, and a DO_CHANGE_SPEED's speed (param2).
    Other params are not compared: ArduPilot keeps only some of them.
    """
    kind = _KIND[mission_type]
    if len(got) != len(items):
        return f"the vehicle holds {len(got)} {kind} items, {len(items)} were sent"
    first = 1 if mission_type == MISSION_TYPE_MISSION else 0
    for item, back in zip(items[first:], got[first:], strict=True):
        if int(back.command) != item.command:
            return (f"{kind} item {item.seq} reads back as command {back.command}, not "
                    f"{item.command}")
        if (int(back.x), int(back.y)) != (to_degE7(item.lat_deg), to_degE7(item.lon_deg)):
            return f"{kind} item {item.seq} reads back at another position"
        if item.command == MAV_CMD_DO_CHANGE_SPEED and not math.isclose(
                float(back.param2), item.params[1], rel_tol=1e-5, abs_tol=1e-4):
            return f"{kind} item {item.seq} reads back with speed {back.param2} m/s"
    return None


def _wait_heartbeat(link: Any, timeout_s: float) -> tuple[int, int]:
    """The (system, component) of the first vehicle heartbeat; our own heartbeats meanwhile."""
    deadline = time.monotonic() + timeout_s
    next_beat = 0.0
    while time.monotonic() < deadline:
        now = time.monotonic()
        if now >= next_beat:
            link.mav.heartbeat_send(MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            next_beat = now + 0.5
        msg = link.recv_match(type="HEARTBEAT", blocking=True,
                              timeout=min(0.25, max(deadline - now, 0.01)))
        if msg is not None and msg.type != MAV_TYPE_GCS and msg.get_srcSystem() != GCS_SYSTEM:
            return int(msg.get_srcSystem()), int(msg.get_srcComponent())
    raise _TransferFailed(f"no vehicle heartbeat within {timeout_s:g} s")


def wait_vehicle_heartbeat(link: Any, timeout_s: float) -> tuple[int, int] | None:
    """The (system, component) of the first vehicle heartbeat on ``link``, or None.

    Only GCS heartbeats are sent meanwhile (so a ``udpin`` vehicle learns our address).
    """
    try:
        return _wait_heartbeat(link, timeout_s)
    except _TransferFailed:
        return None


@dataclass(frozen=True, slots=True)
class VesselFiles:
    """A vessel's mission, fence and rally items as its run folder holds them."""

    name: str
    mission: list[MissionItem]
    fence: list[MissionItem]
    rally: list[MissionItem]
    fence_note: str = ""


def _fence_note(plan_doc: Mapping[str, Any]) -> str:
    """What the boat must know about the fence it gets ("" when nothing)."""
    polygons = plan_doc["geoFence"]["polygons"]
    if not polygons:
        return "; no geofence in the run: the boat's fence was cleared"
    inclusions = sum(1 for p in polygons if p["inclusion"])
    if inclusions > 1:
        return (f"; the fence has {inclusions} inclusion polygons: set FENCE_OPTIONS bit 1 "
                "(union of inclusion areas)")
    return ""


def _vessel_files(run_dir: Path, names: Sequence[str]) -> dict[str, VesselFiles]:
    summary = read_summary(run_dir)
    in_run = [v["name"] for v in summary["vessels"]]
    stems = vessel_stems(in_run)
    out = {}
    for name in names:
        if name not in stems:
            raise ParameterError(
                f"vessel {name!r} is not in the run {run_dir} (vessels: {', '.join(in_run)})")
        mission_path = run_dir / f"{stems[name]}{WAYPOINTS_SUFFIX}"
        if not mission_path.exists():
            raise InputFileError(mission_path, "no mission file (a text-grid run has none: "
                                               "plan on a geo-referenced chart to upload)")
        plan_doc = read_plan(run_dir / f"{stems[name]}{PLAN_SUFFIX}")
        out[name] = VesselFiles(name, read_waypoints(mission_path), fence_items(plan_doc),
                                rally_items(plan_doc), _fence_note(plan_doc))
    return out


def load_vessel_files(run_dir: str | os.PathLike[str], names: Sequence[str]
                      ) -> dict[str, VesselFiles]:
    """Each named vessel's mission, fence and rally items from a run folder.

    Raises
    ------
    InputFileError
        When the folder's summary or a vessel's mission files are missing or corrupt.
    ParameterError
        When a name is not a vessel of the run.
    """
    return _vessel_files(Path(run_dir), names)


def transfer_on_link(link: Any, target: tuple[int, int], files: VesselFiles, *, send: bool,
                     timeout_s: float = 1.5, retries: int = 3) -> str | None:
    """Optionally upload ``files`` on an open link, then read all back and compare.

    Returns None when the vehicle holds exactly the run folder's mission, fence
    and rally points, else why not (a failed transfer or the first difference).
    """
    session = _Session(link, target[0], target[1], timeout_s, retries)
    sent = ((MISSION_TYPE_MISSION, files.mission), (MISSION_TYPE_FENCE, files.fence),
            (MISSION_TYPE_RALLY, files.rally))
    try:
        if send:
            for mission_type, items in sent:
                if items or mission_type == MISSION_TYPE_MISSION:
                    session.upload(items, mission_type)
        for mission_type, items in sent:
            if not items and mission_type != MISSION_TYPE_MISSION:
                continue
            problem = _compare_read_back(items, session.download(mission_type), mission_type)
            if problem is not None:
                return f"read-back differs: {problem}"
    except _TransferFailed as exc:
        return str(exc)
    return None


def _install_key(link: Any, target: tuple[int, int], signing: LinkSigning, timeout_s: float,
                 retries: int) -> None:
    """SETUP_SIGNING to the vehicle until its packets come signed with our key."""
    assert signing.key is not None
    for _ in range(retries + 1):
        link.mav.setup_signing_send(target[0], target[1], list(signing.key),
                                    signing_timestamp())
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not signing.peer_signs():
            link.recv_match(blocking=True, timeout=min(0.1, timeout_s))
        if signing.peer_signs():
            return
    raise _TransferFailed(
        "the vehicle did not take the signing key (SETUP_SIGNING): its packets are not "
        "signed with it; a vehicle that already signs takes a new key only over its USB "
        f"cable{signing_hint(link, signing)}")


def _signing_note(signing: LinkSigning) -> str:
    """How the link was signed, for the report ("" without a key)."""
    if not signing.enabled:
        return ""
    c = signing.counts()
    if not signing.peer_signs():
        return "; we signed, the vehicle did NOT sign (its unsigned packets were accepted)"
    return (f"; signed both ways ({c.unsigned_ignored} unsigned, {c.bad_signature} badly "
            "signed packets ignored)")


def _upload_one(files: VesselFiles, connection: str, *, timeout_s: float, retries: int,
                heartbeat_timeout_s: float, verify: bool, signing_key: bytes | None = None,
                setup_signing: bool = False) -> UploadReport:
    started = time.monotonic()
    counts = (len(files.mission), len(files.fence), len(files.rally))
    session: _Session | None = None
    link = None
    signing = LinkSigning(signing_key, role="station")
    try:
        link = open_link(connection)
        signing.attach(link)
        target = _wait_heartbeat(link, heartbeat_timeout_s)
        session = _Session(link, target[0], target[1], timeout_s, retries)
        if setup_signing:
            _install_key(link, target, signing, timeout_s, retries)
        session.upload(files.mission, MISSION_TYPE_MISSION)
        session.upload(files.fence, MISSION_TYPE_FENCE)  # empty: clears an old fence
        if files.rally:
            session.upload(files.rally, MISSION_TYPE_RALLY)
        detail = "accepted"
        if verify:
            sent = ((MISSION_TYPE_MISSION, files.mission), (MISSION_TYPE_FENCE, files.fence),
                    (MISSION_TYPE_RALLY, files.rally))
            for mission_type, items in sent:
                if not items and mission_type == MISSION_TYPE_RALLY:
                    continue
                problem = _compare_read_back(items, session.download(mission_type),
                                             mission_type)
                if problem is not None:
                    raise _TransferFailed(f"read-back differs: {problem}")
            detail = "accepted and read back identical"
        if setup_signing:
            detail = "signing key installed; " + detail
        detail += files.fence_note + _signing_note(signing)
        ok = True
    except _TransferFailed as exc:
        ok, detail = False, str(exc)
        if "signing key" not in detail:
            detail += signing_hint(link, signing)
    except (OSError, ValueError) as exc:
        ok, detail = False, f"cannot use the link: {exc}"
    finally:
        if link is not None:
            link.close()
    return UploadReport(
        vessel=files.name, connection=connection, ok=ok, mission_items=counts[0],
        fence_items=counts[1], rally_items=counts[2],
        retries=0 if session is None else session.retries_used, detail=detail,
        target_system=None if session is None else session.target_system,
        duration_s=time.monotonic() - started,
    )


def upload_missions(
    run_dir: str | os.PathLike[str],
    connections: Mapping[str, str],
    *,
    timeout_s: float = 1.5,
    retries: int = 3,
    heartbeat_timeout_s: float = 5.0,
    verify: bool = True,
    signing_key: bytes | None = None,
    setup_signing: bool = False,
) -> list[UploadReport]:
    """Upload each named vessel's mission, fence and rally points from a run folder.

    Parameters
    ----------
    run_dir : path-like
        A ``missions/RUN`` folder of a geo-referenced run.
    connections : mapping of str to str
        Vessel name -> pymavlink connection string (e.g. ``udpout:10.0.0.5:14550``),
        one link and one vehicle per vessel.
    timeout_s : float, optional
        Seconds to wait for each answer before re-sending (the MAVLink devguide's 1.5 s).
    retries : int, optional
        Re-sends in a row before the transfer fails.
    heartbeat_timeout_s : float, optional
        Seconds to wait for the vehicle's first heartbeat.
    verify : bool, optional
        Read the mission back after the upload and compare it.
    signing_key : bytes, optional
        The 32-byte MAVLink 2 signing secret: sign every packet, ignore the
        vessel's unsigned ones once it signs (:mod:`.signing`).
    setup_signing : bool, optional
        Install ``signing_key`` on every vessel first (SETUP_SIGNING; over a cable).

    Returns
    -------
    list of UploadReport
        One per vessel, in ``connections`` order; a failure is reported, not raised.

    Raises
    ------
    InputFileError
        When the run folder or a vessel's mission files are missing or corrupt.
    ParameterError
        When a vessel is not in the run or a connection string is malformed, or
        ``setup_signing`` without a key.
    """
    if setup_signing and signing_key is None:
        raise ParameterError("--setup-signing needs --signing-key FILE (the key to install)")
    if not (math.isfinite(timeout_s) and timeout_s > 0):
        raise ParameterError(f"timeout must be > 0 s, got {timeout_s}")
    if retries < 0:
        raise ParameterError(f"retries must be >= 0, got {retries}")
    if not connections:
        raise ParameterError("no vessel to upload to: give --connect VESSEL=CONNECTION")
    folder = existing_run_folder(run_dir)
    for text in connections.values():
        validate_connection(text)
    files = _vessel_files(folder, list(connections))
    reports = []
    for name, connection in connections.items():
        report = _upload_one(files[name], connection, timeout_s=timeout_s, retries=retries,
                             heartbeat_timeout_s=heartbeat_timeout_s, verify=verify,
                             signing_key=signing_key, setup_signing=setup_signing)
        LOG.info("%s", report.line())
        reports.append(report)
    return reports
