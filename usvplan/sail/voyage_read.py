"""Read a voyage MCAP (:mod:`usvplan.sail.voyage_log`) back into plain arrays for figures.

Positions come from ``/voyage/VESSEL/fix`` and ``/voyage/VESSEL/planned``
(foxglove.LocationFix), the schedule from ``/voyage/VESSEL/schedule`` (plan time,
lag, slot error), the formation error from ``/voyage/fleet`` and the holds from
``/voyage/holds``. Vessel order is the metadata record ``usvplan.voyage``'s.

The file is read as a stream, record by record, so a log whose writer was
killed (no summary, no footer, perhaps half a chunk at the end: see
:mod:`usvplan.sail.voyage_log`) reads up to its last whole chunk; its status is
then ``cut short``.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
import zstandard
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata
from mcap.stream_reader import StreamReader
from numpy.typing import NDArray

from usvplan.errors import InputFileError

__all__ = ["CUT_SHORT", "VesselVoyage", "VoyageRecord", "read_voyage"]

CUT_SHORT = "cut short"
"""The status of a log that ends without its footer (its writer was killed)."""


@dataclass(frozen=True, slots=True)
class VesselVoyage:
    """One vessel's voyage: positions ``(n, 2)`` as (lat, lon) degrees, schedule over plan time."""

    name: str
    actual_latlon: NDArray[np.float64]
    planned_latlon: NDArray[np.float64]
    plan_time_s: NDArray[np.float64]
    lag_s: NDArray[np.float64]
    slot_error_m: NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class VoyageRecord:
    """A whole voyage: vessels (leader first), fleet formation error over the leader's plan time.

    ``status`` is the one the log recorded at its end, or :data:`CUT_SHORT` when it has no
    end (``cut_short``); ``log_span_s`` is the time from its first message to its last.
    """

    path: Path
    status: str
    vessels: tuple[VesselVoyage, ...]
    fleet_time_s: NDArray[np.float64]
    formation_error_m: NDArray[np.float64]
    holds: tuple[str, ...]
    cut_short: bool = False
    log_span_s: float = 0.0


@dataclass(slots=True)
class _Scan:
    """What a pass over the records found besides the messages."""

    metadata: dict[str, dict[str, str]]
    finished: bool = False
    cut: str = ""


# what a record cut off in the middle raises, from the stream, the chunk's zstd or its CRC
_TRUNCATED = (McapError, struct.error, ValueError, zstandard.ZstdError)


def _messages(f: BinaryIO, scan: _Scan) -> Iterator[tuple[str, int, bytes]]:
    """``(topic, log_time_ns, data)`` of every message of a voyage MCAP, in file order.

    Metadata records go to ``scan.metadata``; a file that ends without its footer
    (or in the middle of a record) ends the iteration with ``scan.cut`` saying why,
    once the header and the ``usvplan.voyage`` record were read.
    """
    topics: dict[int, str] = {}
    records = StreamReader(f, validate_crcs=True).records
    while True:
        try:
            record = next(records)
        except StopIteration:
            return
        except _TRUNCATED as exc:
            if "usvplan.voyage" not in scan.metadata:
                raise
            scan.cut = f"{type(exc).__name__} {exc}".strip()
            return
        if isinstance(record, Message):
            yield topics[record.channel_id], record.log_time, record.data
        elif isinstance(record, Channel):
            topics[record.id] = record.topic
        elif isinstance(record, Metadata):
            scan.metadata[record.name] = record.metadata
        elif isinstance(record, Footer):
            scan.finished = True


def _array(rows: list[list[float]], width: int) -> NDArray[np.float64]:
    return np.asarray(rows, dtype=np.float64).reshape(-1, width)


def read_voyage(path: str | Path) -> VoyageRecord:
    """Read ``voyage-....mcap``.

    Raises
    ------
    InputFileError
        When the file is missing, not an MCAP, or not a usvplan voyage log (a log cut
        short is read up to its last whole chunk).
    """
    p = Path(path)
    fixes: dict[tuple[str, str], list[list[float]]] = {}
    sched: dict[str, list[list[float]]] = {}
    fleet: list[list[float]] = []
    holds: list[str] = []
    scan = _Scan({})
    first_ns = last_ns = 0
    try:
        with p.open("rb") as f:
            for topic, log_ns, data in _messages(f, scan):
                first_ns, last_ns = first_ns or log_ns, max(last_ns, log_ns)
                doc = json.loads(data)
                parts = topic.split("/")
                if len(parts) == 4 and parts[1] == "voyage" and parts[3] in ("fix", "planned"):
                    fixes.setdefault((doc["frame_id"], parts[3]), []).append(
                        [doc["latitude"], doc["longitude"]])
                elif len(parts) == 4 and parts[3] == "schedule":
                    sched.setdefault(doc["vessel"], []).append(
                        [doc["plan_time_s"], doc["lag_s"], doc.get("slot_error_m", np.nan)])
                elif topic == "/voyage/fleet":
                    fleet.append([doc["plan_time_s"], doc["formation_error_m"]])
                elif topic == "/voyage/holds" and doc["action"] == "hold":
                    holds.append(f"{doc['rule']} ({doc['vessel']}): {doc['detail']}")
    except FileNotFoundError:
        raise InputFileError(p, "not found") from None
    except (*_TRUNCATED, OSError, KeyError, EOFError) as exc:
        raise InputFileError(p, f"is not a readable voyage MCAP ({str(exc) or type(exc).__name__})"
                             ) from None
    meta = scan.metadata
    if "usvplan.voyage" not in meta:
        raise InputFileError(p, "is not a usvplan voyage log (no usvplan.voyage record)")
    names = [n for n in meta["usvplan.voyage"].get("vessels", "").split(",") if n]
    cut_short = not scan.finished
    vessels = []
    for name in names:
        s = _array(sched.get(name, []), 3)
        vessels.append(VesselVoyage(name, _array(fixes.get((name, "fix"), []), 2),
                                    _array(fixes.get((name, "planned"), []), 2),
                                    s[:, 0], s[:, 1], s[:, 2]))
    fl = _array(fleet, 2)
    status = CUT_SHORT if cut_short else meta.get("usvplan.status", {}).get("status", "unknown")
    return VoyageRecord(p, status, tuple(vessels), fl[:, 0], fl[:, 1], tuple(holds),
                        cut_short=cut_short, log_span_s=(last_ns - first_ns) / 1e9)
