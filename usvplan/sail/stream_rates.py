"""Telemetry rates: ask each vessel for them, fall back for autopilots that refuse, measure.

``run`` asks every vessel for GLOBAL_POSITION_INT, GPS_RAW_INT and MISSION_CURRENT
at the wanted rate with MAV_CMD_SET_MESSAGE_INTERVAL (MAVLink's message interval
protocol). A vessel that does not accept it (UNSUPPORTED, an older or another
autopilot; or no answer) is asked the older way, REQUEST_DATA_STREAM of
MAV_DATA_STREAM_POSITION and MAV_DATA_STREAM_EXTENDED_STATUS (ArduPilot's groups of
those messages, at whole Hz; it sends no answer). Whatever was asked, what counts
is what comes: the rates are measured over a window once every vessel has its
fix, reported one line a vessel, and a vessel whose position comes slower than
:data:`MIN_POSITION_HZ` stops the start (the control loop and the GPS gate would
act on stale positions), before anything is armed.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from usvplan.errors import SafetyError
from usvplan.sail.fleet import Fleet
from usvplan.sail.link import (
    MAV_CMD_SET_MESSAGE_INTERVAL,
    MAV_DATA_STREAM_EXTENDED_STATUS,
    MAV_DATA_STREAM_POSITION,
    result_name,
)

__all__ = ["MIN_POSITION_HZ", "STREAMS", "StreamRates", "ask_rates", "measure_rates",
           "require_position_rate"]

#: The messages ``run`` needs, and their ids.
STREAMS = (("GLOBAL_POSITION_INT", 33), ("GPS_RAW_INT", 24), ("MISSION_CURRENT", 42))
MIN_POSITION_HZ = 2.0
"""The slowest position stream ``run`` sails with, Hz."""
JITTER = 0.05
"""The share by which a measured rate may fall short of the bound (arrival jitter)."""


@dataclass(frozen=True, slots=True)
class StreamRates:
    """What one vessel was asked (``how``) and the rates it sends, Hz by message name."""

    vessel: str
    how: str
    rates_hz: dict[str, float]

    @property
    def position_hz(self) -> float:
        """The rate of GLOBAL_POSITION_INT, Hz."""
        return self.rates_hz.get("GLOBAL_POSITION_INT", 0.0)

    def line(self) -> str:
        """One line for the operator and the voyage log."""
        sent = ", ".join(f"{name} {self.rates_hz.get(name, 0.0):.1f} Hz" for name, _ in STREAMS)
        return f"{self.vessel}: sends {sent} ({self.how})"


def ask_rates(fleet: Fleet, rate_hz: float) -> dict[str, str]:
    """Ask every vessel for :data:`STREAMS` at ``rate_hz``; how each was asked, by vessel."""
    interval_us = 1e6 / rate_hz
    refused: dict[str, str] = {}
    for _, msg_id in STREAMS:  # a vessel that refused one is not asked the others
        asking = [n for n in fleet.links if n not in refused]
        for name, r in fleet.command_all(MAV_CMD_SET_MESSAGE_INTERVAL,
                                         (float(msg_id), interval_us), names=asking,
                                         warn=False).items():
            if not r.ok:
                refused[name] = result_name(r.result)
    how: dict[str, str] = {}
    for name, link in fleet.links.items():
        if name in refused:
            link.request_data_streams((MAV_DATA_STREAM_POSITION,
                                       MAV_DATA_STREAM_EXTENDED_STATUS), rate_hz)
            how[name] = (f"asked {rate_hz:g} Hz: SET_MESSAGE_INTERVAL {refused[name]}, "
                         "then REQUEST_DATA_STREAM")
        else:
            how[name] = f"asked {rate_hz:g} Hz with SET_MESSAGE_INTERVAL"
    return how


def measure_rates(fleet: Fleet, how: dict[str, str], window_s: float) -> list[StreamRates]:
    """The rates every vessel sends, measured over the next ``window_s`` wall seconds."""
    since = time.monotonic()
    time.sleep(window_s)
    return [StreamRates(name, how.get(name, ""), link.rates_hz(since))
            for name, link in fleet.links.items()]


def require_position_rate(rates: Sequence[StreamRates], min_hz: float = MIN_POSITION_HZ
                          ) -> None:
    """Raise SafetyError naming the vessels whose position comes slower than ``min_hz``."""
    slow = [r for r in rates if r.position_hz < min_hz * (1.0 - JITTER)]
    if slow:
        raise SafetyError(
            "position too slow: " + "; ".join(f"{r.vessel} {r.position_hz:.1f} Hz" for r in slow)
            + f" (at least {min_hz:g} Hz needed: raise the autopilot's stream rate, e.g. "
            "ArduPilot SRn_POSITION); the fleet was not started, nothing armed")
