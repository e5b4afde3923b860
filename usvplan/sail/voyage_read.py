"""Read a voyage MCAP (:mod:`usvplan.sail.voyage_log`) back into plain arrays for figures.

Positions come from ``/voyage/VESSEL/fix`` and ``/voyage/VESSEL/planned``
(foxglove.LocationFix), the schedule from ``/voyage/VESSEL/schedule`` (plan time,
lag, slot error), the formation error from ``/voyage/fleet`` and the holds from
``/voyage/holds``. Vessel order is the metadata record ``usvplan.voyage``'s.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from numpy.typing import NDArray

from usvplan.errors import InputFileError

__all__ = ["VesselVoyage", "VoyageRecord", "read_voyage"]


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
    """A whole voyage: vessels (leader first), fleet formation error over the leader's plan time."""

    path: Path
    status: str
    vessels: tuple[VesselVoyage, ...]
    fleet_time_s: NDArray[np.float64]
    formation_error_m: NDArray[np.float64]
    holds: tuple[str, ...]


def _array(rows: list[list[float]], width: int) -> NDArray[np.float64]:
    return np.asarray(rows, dtype=np.float64).reshape(-1, width)


def read_voyage(path: str | Path) -> VoyageRecord:
    """Read ``voyage-....mcap``.

    Raises
    ------
    InputFileError
        When the file is missing, not a finished MCAP, or not a usvplan voyage log.
    """
    p = Path(path)
    fixes: dict[tuple[str, str], list[list[float]]] = {}
    sched: dict[str, list[list[float]]] = {}
    fleet: list[list[float]] = []
    holds: list[str] = []
    try:
        with p.open("rb") as f:
            reader = make_reader(f)
            meta = {m.name: m.metadata for m in reader.iter_metadata()}
            if "usvplan.voyage" not in meta:
                raise InputFileError(p, "is not a usvplan voyage log (no usvplan.voyage record)")
            names = [n for n in meta["usvplan.voyage"].get("vessels", "").split(",") if n]
            for _, channel, message in reader.iter_messages():
                doc = json.loads(message.data)
                parts = channel.topic.split("/")
                if len(parts) == 4 and parts[1] == "voyage" and parts[3] in ("fix", "planned"):
                    fixes.setdefault((doc["frame_id"], parts[3]), []).append(
                        [doc["latitude"], doc["longitude"]])
                elif len(parts) == 4 and parts[3] == "schedule":
                    sched.setdefault(doc["vessel"], []).append(
                        [doc["plan_time_s"], doc["lag_s"], doc.get("slot_error_m", np.nan)])
                elif channel.topic == "/voyage/fleet":
                    fleet.append([doc["plan_time_s"], doc["formation_error_m"]])
                elif channel.topic == "/voyage/holds" and doc["action"] == "hold":
                    holds.append(f"{doc['rule']} ({doc['vessel']}): {doc['detail']}")
    except FileNotFoundError:
        raise InputFileError(p, "not found") from None
    except (McapError, OSError, ValueError, KeyError, EOFError) as exc:
        raise InputFileError(p, f"is not a readable voyage MCAP ({exc})") from None
    vessels = []
    for name in names:
        s = _array(sched.get(name, []), 3)
        vessels.append(VesselVoyage(name, _array(fixes.get((name, "fix"), []), 2),
                                    _array(fixes.get((name, "planned"), []), 2),
                                    s[:, 0], s[:, 1], s[:, 2]))
    fl = _array(fleet, 2)
    return VoyageRecord(p, meta.get("usvplan.status", {}).get("status", "unfinished"),
                        tuple(vessels), fl[:, 0], fl[:, 1], tuple(holds))
