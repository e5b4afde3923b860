"""A vessel that rebooted mid-voyage: held with the fleet until it is checked and ready again.

The link counts reboots (``time_boot_ms`` went back, :mod:`usvplan.sail.link`) and
keeps the vessel's clock continuous, so its plan time keeps its place. An
autopilot after a reboot is disarmed, in its initial mode, its mission stored
but not started (ArduPilot restarts it from the first item), and nothing says
the mission it holds is still ours. So a reboot holds the whole fleet
(:meth:`RebootWatch.hold`), and while held :meth:`RebootWatch.settle` brings
the vessel back, retrying every :data:`RETRY_S` wall seconds:

1. its mission is read back and compared with the run folder (uploaded again
   first when it differs and ``run --upload`` was given);
2. once it has a 3D fix: MAV_CMD_DO_SET_MISSION_CURRENT to the item it was
   heading for before the reboot, LOITER, and arming (each acknowledged).

Only then may the fleet resume (``--resume`` as for any hold: AUTO to all,
which continues each mission at its current item).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from usvplan.sail.fleet import Fleet
from usvplan.sail.link import (
    MAV_CMD_COMPONENT_ARM_DISARM,
    MAV_CMD_DO_SET_MISSION_CURRENT,
    MODE_LOITER,
    VesselState,
)
from usvplan.sail.rules import Hold

__all__ = ["RETRY_S", "RebootWatch"]

RETRY_S = 2.0
Say = Callable[[str, str], None]


@dataclass(slots=True)
class RebootWatch:
    """Which vessels rebooted and are not ready again (see the module docstring)."""

    fleet: Fleet
    upload: bool
    timeout_s: float
    retries: int
    ready: dict[str, int] = field(default_factory=dict)  # reboots dealt with, by vessel
    mission_ok: dict[str, int] = field(default_factory=dict)
    next_try: dict[str, float] = field(default_factory=dict)

    def pending(self, states: Mapping[str, VesselState]) -> list[str]:
        """The vessels that rebooted and are not ready again."""
        return [n for n, s in states.items() if s.reboots > self.ready.get(n, 0)]

    def hold(self, states: Mapping[str, VesselState]) -> Hold | None:
        """The hold for a vessel that rebooted (None when none did)."""
        waiting = self.pending(states)
        if not waiting:
            return None
        return Hold("reboot", waiting[0], "rebooted (its time_boot_ms started again): the "
                    "fleet is held until its mission is checked and it is armed again")

    def settle(self, states: Mapping[str, VesselState], say: Say) -> bool:
        """One try at each vessel due; True when none is pending."""
        now = time.monotonic()
        for name in self.pending(states):
            if now < self.next_try.get(name, 0.0):
                continue
            self.next_try[name] = now + RETRY_S
            self._settle_one(name, states[name], say)
        return not self.pending(states)

    def _settle_one(self, name: str, s: VesselState, say: Say) -> None:
        fleet = self.fleet
        if self.mission_ok.get(name, 0) < s.reboots:
            if fleet.recheck_mission(name, upload=self.upload, timeout_s=self.timeout_s,
                                     retries=self.retries) is not None:
                say("warning", f"{name}: held: its mission could not be checked after its "
                    f"reboot; trying again in {RETRY_S:g} s")
                return
            self.mission_ok[name] = s.reboots
        if s.fix_type < 3:
            say("info", f"{name}: waiting for its 3D GPS fix after its reboot")
            return
        if s.resume_seq is not None and s.resume_seq > 0:  # else it starts at the top
            r = fleet.command_all(MAV_CMD_DO_SET_MISSION_CURRENT, (float(s.resume_seq),),
                                  names=[name])[name]
            if not r.ok:
                say("warning", f"{name}: mission item after its reboot refused: {r.line()}")
                return
        loiter = fleet.set_mode_all(MODE_LOITER, names=[name])[name]
        armed = fleet.command_all(MAV_CMD_COMPONENT_ARM_DISARM, (1.0,), names=[name])[name]
        if not (loiter.ok and armed.ok):
            bad = loiter if not loiter.ok else armed
            say("warning", f"{name}: not ready after its reboot: {bad.line()}")
            return
        self.ready[name] = s.reboots
        at = "" if s.resume_seq is None else f" at mission item {s.resume_seq}"
        say("info", f"{name}: ready again after its reboot{at}: mission checked, LOITER, armed")
