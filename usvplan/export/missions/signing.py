"""MAVLink 2 message signing on one link, as ArduPilot does it (ground station and vessel).

Signing authenticates packets; it does not encrypt them. A signed packet ends
with 13 bytes: the ``link_id`` (one byte), a 48-bit timestamp in units of
10 microseconds since 2015-01-01 00:00 UTC, and the first 6 bytes of
SHA-256(secret key + header + payload + CRC + link_id + timestamp). A receiver
with the key accepts a signed packet when the signature matches and its
timestamp is newer than the last one of the same stream ``(link_id, system,
component)``; a stream never seen before may be at most one minute behind the
receiver's own timestamp. pymavlink does all of this
(``MAVLink.check_signature``); this module says what a usvplan link does with it:

- **the secret** is 32 bytes; :func:`read_signing_key` reads a key file, which
  holds either exactly those 32 bytes (``head -c 32 /dev/urandom > fleet.key``)
  or them as 64 hexadecimal digits (a text file, with or without a newline);
- **every packet sent is signed** (MAVLink 2; usvplan's links never send MAVLink 1);
- **unsigned packets** go to an accept rule (pymavlink's ``allow_unsigned_callback``,
  which also hears the badly signed ones):

  * a *vessel* (``sim-boat``; ArduPilot's ``GCS_Signing.cpp``) accepts only
    RADIO_STATUS and RADIO unsigned, the reports a telemetry radio inserts, and
    rejects everything else: a ground station without the key gets telemetry
    but no command, mission or mode change through;
  * a *ground station* accepts a vessel's unsigned packets until the vessel
    has sent one good signature (a vessel that has no key yet), and from then
    on ignores them, except the radios' reports; a badly signed packet (another
    key, or a replay) is never accepted;

  every one accepted or rejected is counted (:class:`SigningCounts`);
- **the timestamp** starts at the wall clock and goes up by one a packet; it is
  moved on to the wall clock again once a second (:meth:`LinkSigning.keep_time`,
  ArduPilot's ``update_signing_timestamp`` from GPS time), so that a vessel
  that has been up for hours is not a minute behind a ground station that just
  started;
- **SETUP_SIGNING** (message 256) installs a key on a vessel: the secret and an
  initial timestamp; an all-zero key with timestamp 0 turns signing off. A
  vessel without a key accepts it from anyone, so it is sent over a cable
  (ArduPilot's USB port always accepts unsigned packets); a vessel that signs
  takes it only signed with its current key. The vessel does not answer it: the
  sender sees it took the key when the vessel's packets come signed with it.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from usvplan.errors import InputFileError

__all__ = [
    "KEY_BYTES",
    "UNSIGNED_ACCEPTED",
    "LinkSigning",
    "SigningCounts",
    "read_signing_key",
    "signing_hint",
    "signing_timestamp",
]

KEY_BYTES = 32
#: 2015-01-01 00:00:00 UTC as a Unix time, the epoch of signing timestamps.
EPOCH_2015_S = 1420070400
#: Messages accepted unsigned on a signing link (ArduPilot's accept list): a radio's reports.
UNSIGNED_ACCEPTED = frozenset({mavlink2.MAVLINK_MSG_ID_RADIO_STATUS,
                               mavlink2.MAVLINK_MSG_ID_RADIO})
_HEX = frozenset("0123456789abcdefABCDEF")

Role = Literal["station", "vessel"]


def read_signing_key(path: str | os.PathLike[str]) -> bytes:
    """The 32-byte secret of a key file: 32 raw bytes, or 64 hex digits as text.

    Raises
    ------
    InputFileError
        When the file cannot be read, holds anything else, or holds the all-zero
        key (which means "signing off" in SETUP_SIGNING).
    """
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise InputFileError(path, f"cannot read the signing key ({exc.strerror or exc})"
                             ) from None
    key: bytes | None = None
    if len(data) == KEY_BYTES:
        key = data
    else:
        text = data.strip()
        if len(text) == 2 * KEY_BYTES and all(chr(c) in _HEX for c in text):
            key = bytes.fromhex(text.decode("ascii"))
    if key is None:
        raise InputFileError(path, f"a signing key is {KEY_BYTES} bytes (or {2 * KEY_BYTES} "
                             f"hex digits); this file holds {len(data)} bytes")
    if not any(key):
        raise InputFileError(path, "the all-zero signing key turns signing off; use a "
                             "random one (head -c 32 /dev/urandom > FILE)")
    return key


def signing_timestamp(wall_s: float | None = None) -> int:
    """A signing timestamp: 10 us units since 2015-01-01 UTC (of ``wall_s``, default now)."""
    now = time.time() if wall_s is None else wall_s
    return int(max(now - EPOCH_2015_S, 0.0) * 100_000)


@dataclass(frozen=True, slots=True)
class SigningCounts:
    """What a link's signing let through and what it ignored, packets since it was set up.

    ``signed`` good signatures; ``unsigned_accepted`` unsigned packets let in by
    the accept rule; ``unsigned_ignored`` unsigned packets ignored;
    ``bad_signature`` signed packets ignored (another key, or a replayed or old
    timestamp).
    """

    signed: int = 0
    unsigned_accepted: int = 0
    unsigned_ignored: int = 0
    bad_signature: int = 0


class LinkSigning:
    """Signing on one pymavlink link, for a ground ``station`` or a ``vessel`` (module docstring).

    Parameters
    ----------
    key : bytes or None
        The 32-byte secret; None: no signing (a vessel may get a key later by
        SETUP_SIGNING, see :meth:`install`).
    role : "station" or "vessel"
        Which accept rule applies to unsigned packets.
    """

    def __init__(self, key: bytes | None, *, role: Role, link_id: int = 0) -> None:
        if key is not None and len(key) != KEY_BYTES:
            raise ValueError(f"a signing key is {KEY_BYTES} bytes, got {len(key)}")
        self.key = key
        self.role = role
        self.link_id = link_id
        self._link: Any = None
        self._badsig_seen = 0
        self._accepted = 0
        self._ignored = 0
        self._bad = 0

    @property
    def enabled(self) -> bool:
        """Whether the link signs (has a key)."""
        return self.key is not None

    def attach(self, link: Any, *, initial_timestamp: int | None = None) -> None:
        """Sign ``link`` (a pymavlink connection) with the key; nothing when there is none."""
        self._link = link
        if self.key is None:
            return
        signing = link.mav.signing
        self._badsig_seen = signing.badsig_count
        start = signing_timestamp() if initial_timestamp is None else initial_timestamp
        link.setup_signing(self.key, sign_outgoing=True, allow_unsigned_callback=self._allow,
                           initial_timestamp=max(start, signing.timestamp),
                           link_id=self.link_id)

    def install(self, key: bytes, initial_timestamp: int) -> bool:
        """A vessel's SETUP_SIGNING: take ``key`` from now on, or stop signing (all zero, 0).

        Returns whether the link signs afterwards.
        """
        if self._link is None:
            raise RuntimeError("install a signing key on an attached link")
        if not any(key) and initial_timestamp == 0:
            self.key = None
            self._link.disable_signing()
            return False
        self.key = bytes(key)
        self.attach(self._link, initial_timestamp=initial_timestamp)
        return True

    def keep_time(self) -> None:
        """Move the signing timestamp on to the wall clock (never back); about once a second."""
        if self._link is None or self.key is None:
            return
        signing = self._link.mav.signing
        signing.timestamp = max(signing.timestamp, signing_timestamp())

    def peer_signs(self) -> bool:
        """Whether a packet with a good signature came in on the link."""
        return self._link is not None and self._link.mav.signing.goodsig_count > 0

    def counts(self) -> SigningCounts:
        """The counters so far."""
        good = 0 if self._link is None else int(self._link.mav.signing.goodsig_count)
        return SigningCounts(good, self._accepted, self._ignored, self._bad)

    def _allow(self, mav: Any, msg_id: int) -> bool:
        """The accept rule pymavlink asks about a packet without a good signature."""
        bad = mav.signing.badsig_count != self._badsig_seen
        self._badsig_seen = mav.signing.badsig_count
        if msg_id in UNSIGNED_ACCEPTED:
            ok = True
        elif self.role == "vessel" or bad:
            ok = False
        else:
            ok = mav.signing.goodsig_count == 0  # the vessel has not signed yet
        if ok:
            self._accepted += 1
        elif bad:
            self._bad += 1
        else:
            self._ignored += 1
        return ok

    def line(self, name: str) -> str:
        """One line on the link's signing for the operator (``name`` the vessel)."""
        c = self.counts()
        if self.key is None:
            return f"{name}: not signed"
        if self.role == "station" and c.signed == 0:
            return (f"{name}: we signed, the vessel did NOT: its {c.unsigned_accepted} "
                    "unsigned packets were accepted (install the key with `usvplan upload "
                    "--signing-key FILE --setup-signing` over a cable)")
        return (f"{name}: signed link: {c.signed} signed packets in, {c.unsigned_ignored} "
                f"unsigned ignored, {c.bad_signature} with a bad signature ignored, "
                f"{c.unsigned_accepted} unsigned accepted")


def signing_hint(link: Any, signing: LinkSigning | None) -> str:
    """Why a vessel may not be answering, from the signing counters ("" when nothing to say)."""
    if link is None:
        return ""
    if signing is None or signing.key is None:
        if getattr(link.mav.signing, "sig_count", 0):
            return ("; the vessel signs its messages (MAVLink 2 signing) and ignores unsigned "
                    "ones: give --signing-key FILE")
        return ""
    c = signing.counts()
    if c.bad_signature and not c.signed:
        return (f"; its {c.bad_signature} signed packets do not match --signing-key: the "
                "vessel has another key")
    return ""
